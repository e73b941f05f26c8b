"""ghgg side of the throw comparison across MuJoCo versions (mujoco 4.1, the project venv): see throw_versions.md.

Modes:
  export      throw_versions/FetchPickAndThrow.xml: our FetchPickAndThrow model as MJCF that mujoco 2.3.7 parses,
              made as mujoco_versions_setup.py makes FetchPickNoObstacle's and checked to compile under 4.1 to
              ghgg.envs.sim.build_model's arrays (with the native and with the "mujoco2" weld);
              throw_versions/resets.npz: the MjData state of FetchBatch resets, 20 per bin (object starts drawn as
              ../pick_and_throw/throw_bins.py draws them, seed 0), the goal of each reset set to its bin's point.
  policy      throw_versions/policy_<name>.npz: a run's actor weights and normaliser statistics as plain float32
              arrays, for the numpy policy of throw_versions.py (reads a *copy* of the run dir).
  crosscheck  ghgg's own rollout (FetchBatch + the JAX agent, deterministic) on the same resets, compared with what
              throw_versions.py run wrote under 4.1: actions, grip and block paths, successes; and the numpy policy
              on ghgg's observations against agent.act. Writes throw_versions/crosscheck_<name>[_<weld>].json.

    .venv/bin/python experiments/pick_physics/throw_versions_setup.py export
    .venv/bin/python experiments/pick_physics/throw_versions_setup.py policy /tmp/throwv/agent_ghgg-s1 --name ghgg-s1
    .venv/bin/python experiments/pick_physics/throw_versions_setup.py crosscheck /tmp/throwv/agent_ghgg-s1 \
        --name ghgg-s1

throw_versions/ is results/pick_physics/throw_versions/, or $THROW_VERSIONS_DATA (as throw_versions.py).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # as throw_versions.py: the same float32 sums

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from ghgg.core import agent  # noqa: E402
from ghgg.envs.scenes import FETCH_PICK_AND_THROW, GripperWeld  # noqa: E402
from ghgg.envs.sim.batch import FetchBatch  # noqa: E402
from ghgg.envs.sim.model import build_model  # noqa: E402
from ghgg.runs.loading import load_agent  # noqa: E402
from ghgg.training.rollout import RolloutMode, rollout  # noqa: E402

# The scene the agents were trained on, with this MuJoCo's weld ("native"; the built-in scene has MuJoCo 2.x's now).
SCENE = FETCH_PICK_AND_THROW.replace(gripper_weld=GripperWeld.MUJOCO3)
# Sibling scripts, importable as the folder of the script run is on sys.path.
from mujoco_versions_setup import compare_models, mjcf_for_mujoco2  # noqa: E402 - the same export as before
import throw_versions as tv  # noqa: E402 - the plain stepper / numpy policy

OUT = tv.DATA
XML = OUT / "FetchPickAndThrow.xml"
PER_BIN = 20
START_SEED = 0  # throw_bins.py's default seed: its object starts for 20 episodes per bin are these


def reset_states(batch: FetchBatch) -> dict[str, np.ndarray]:
    """The MjData state of every env of `batch` (its STATE_FIELDS and time), as throw_versions.Env.reset takes it."""
    states = {f: [] for f in tv.STATE_FIELDS}
    time = []
    for i in range(batch.num_envs):
        d = batch.get_data(i)
        for f in tv.STATE_FIELDS:
            states[f].append(np.array(getattr(d, f)))
        time.append(d.time)
    return {**{f: np.stack(v) for f, v in states.items()}, "time": np.array(time)}


def export(per_bin: int = PER_BIN) -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    xml, edits = mjcf_for_mujoco2(SCENE)
    XML.write_text(xml)

    # Under 4.1 the XML must compile to ghgg's model; the stepper's --weld mujoco2 must give ghgg's mujoco2 model.
    check = {}
    for weld in ("native", "mujoco2"):
        scene = SCENE if weld == "native" else SCENE.replace(gripper_weld=GripperWeld.MUJOCO2)
        env = tv.Env(XML, n=1, weld=weld)
        differing, compared = compare_models(build_model(scene), env.m)
        check[weld] = {"arrays_compared": compared, "differing": differing}
        print(f"weld {weld}: compared {compared} MjModel arrays: differing {differing or 'none'}")
    # As on FetchPickNoObstacle, two 4.x-only fields cannot be written for 2.3.7 (actuator_ctrlspec, the stripped
    # input="pos"; eq_data[:, 11]); the crosscheck shows the trajectories do not see them.
    ours = build_model(SCENE)
    theirs = mujoco.MjModel.from_xml_path(str(XML))
    inert = {"actuator_ctrlspec"} | ({"eq_data"} if np.array_equal(ours.eq_data[:, :11], theirs.eq_data[:, :11])
                                     else set())
    bad = sorted({d for c in check.values() for d in c["differing"]} - inert)

    # Reset states: throw_bins.py's object starts, 20 per bin, goals the bins' points.
    points = np.asarray(SCENE.goal.points, float)
    goals = np.repeat(points, per_bin, axis=0)
    starts = SCENE.sample_object_starts(np.random.default_rng(START_SEED), len(goals))
    n = len(goals)
    batch = FetchBatch(SCENE, n, nthread=1)
    batch.reset(object_positions=starts, goals=goals)
    out = reset_states(batch)
    out["object_start"] = starts
    out["goal"] = batch.goals
    out["bin"] = np.repeat(np.arange(len(points)), per_bin)
    out["points"] = points
    np.savez_compressed(OUT / "resets.npz", **out)
    (OUT / "export.json").write_text(json.dumps({
        "mujoco": mujoco.__version__, "scene": SCENE.name, "xml": f"{OUT.name}/{XML.name}", "xml_edits": edits,
        "model_check_under_4.1": check, "differing_but_dynamically_inert": sorted(inert),
        "n_resets": n, "per_bin": per_bin, "bins": points.tolist(),
        "object_starts": f"FETCH_PICK_AND_THROW.sample_object_starts(default_rng({START_SEED}), {n}) "
                         "(as results/throw_bins.py)",
        "step_time": SCENE.step_time, "max_episode_steps": SCENE.max_episode_steps,
        "distance_threshold": SCENE.distance_threshold,
    }, indent=2) + "\n")
    print(f"wrote {XML} and {OUT / 'resets.npz'} ({n} resets)")
    if bad:
        sys.exit(f"the exported XML does not compile to ghgg's model: {bad}")


def export_policy(run_dir: Path, name: str) -> None:
    config, scene, state, iteration = load_agent(run_dir)
    if scene.name != SCENE.name:
        sys.exit(f"{run_dir} is a {scene.name} run")
    arrays = {}
    for k, layer in enumerate(state.actor_params):
        arrays[f"w{k}"] = np.asarray(layer["w"], np.float32)
        arrays[f"b{k}"] = np.asarray(layer["b"], np.float32)
    for key, norm in (("obs", state.obs_normalizer), ("goal", state.goal_normalizer)):
        arrays[f"{key}_mean"] = np.asarray(norm.mean, np.float32)
        arrays[f"{key}_std"] = np.asarray(norm.std, np.float32)
    arrays["norm_clip"] = np.asarray(state.hparams.norm_clip, np.float32)
    arrays["layers"] = np.array(len(state.actor_params))
    arrays["iteration"] = np.array(-1 if iteration is None else iteration)
    arrays["run"] = np.array(run_dir.name)
    arrays["method"] = np.array(str(getattr(config.method, "value", config.method)))
    np.savez_compressed(OUT / f"policy_{name}.npz", **arrays)
    print(f"wrote {OUT / f'policy_{name}.npz'} (iteration {iteration}, {len(state.actor_params)} layers)")


def _diffs(theirs: np.lib.npyio.NpzFile, meta: dict, action, grip, block) -> dict:
    """ghgg's episodes against the stepper's: actions in full, grip / block paths by their float64 digests."""
    diff = np.abs(action.astype(np.float64) - theirs["action"].astype(np.float64))
    final = np.linalg.norm(block[:, -1] - theirs["final_block"], axis=-1)
    return {"action_bitwise_equal": bool(np.array_equal(action, theirs["action"])),
            "action_max_abs_diff": float(diff.max()),
            "action_episodes_within_1e-5": int((diff.max(axis=(1, 2)) <= 1e-5).sum()),
            "grip_bitwise_equal": tv.traj_digest(grip) == meta["sha256_grip"],
            "block_bitwise_equal": tv.traj_digest(block) == meta["sha256_block"],
            "final_block_apart_max_m": float(final.max()), "final_block_apart_over_1cm": int((final > 0.01).sum())}


def crosscheck(run_dir: Path, name: str, weld: str) -> None:
    """Two checks of the stepper's closed loop under 4.1.

    1. physics and observation: ghgg's FetchBatch driven by the *numpy* policy must give the stepper's episodes bit
       for bit (same policy code on both sides, so any difference is the stepper's). On the native weld the
       stepper's episodes are those `throw_versions.py run` wrote (run_<agent>_4.1.0.npz, from resets.npz); with
       --weld mujoco2, which checks the stepper's weld edit against ghgg's gripper_weld = "mujoco2", the stepper
       runs here, from the resets of a mujoco2-weld FetchBatch (its arm settles slightly differently from
       resets.npz's native settle, so both sides start from its own states);
    2. policy: ghgg's own rollout (agent.act, JAX/XLA) on the same resets. XLA's float32 matrix products round
       differently from numpy's, by up to a few 1e-6 per action; closed loop through contacts amplifies that like
       any tiny perturbation, so here outcomes are compared, and the numpy policy on ghgg's observations.
    """
    _, _, state, iteration = load_agent(run_dir)
    policy = tv.Policy(OUT / f"policy_{name}.npz")
    if int(policy.iteration) != iteration:
        sys.exit(f"policy_{name}.npz is of iteration {policy.iteration}, {run_dir} of {iteration}")
    resets = tv.load_resets()
    starts, goals = resets["object_start"], resets["goal"]
    n = len(goals)
    scene = SCENE if weld == "native" else SCENE.replace(gripper_weld=GripperWeld.MUJOCO2)
    report = {"mujoco": mujoco.__version__, "run_dir_copy": str(run_dir), "iteration": iteration, "weld": weld}

    with FetchBatch(scene, n, nthread=1) as env:
        obs = env.reset(object_positions=starts, goals=goals)
        if weld == "native":
            tag = tv.run_tag(name, mujoco.__version__, weld, 0.0)
            theirs = dict(np.load(OUT / f"run_{tag}.npz"))
            meta = json.loads((OUT / f"run_{tag}.json").read_text())
            report["stepper"] = f"run_{tag}.npz (throw_versions.py run: plain mj_step + numpy policy)"
        else:
            own = {**reset_states(env), "goal": goals}
            s_action, s_grip, s_block, s_tilt, _ = tv.closed_loop(policy, own, weld, xml=XML)
            theirs = {"action": s_action, **tv.outcomes(s_grip, s_block, goals, s_tilt)}
            meta = {"sha256_grip": tv.traj_digest(s_grip), "sha256_block": tv.traj_digest(s_block)}
            report["stepper"] = ("throw_versions.closed_loop --weld mujoco2 here, from this FetchBatch's resets "
                                 "(plain mj_step + numpy policy)")
        action = np.empty((n, tv.STEPS, 4), np.float32)
        grip = np.empty((n, tv.STEPS + 1, 3))
        block = np.empty((n, tv.STEPS + 1, 3))
        grip[:, 0], block[:, 0] = obs["observation"][:, 0:3], obs["achieved_goal"]
        for t in range(tv.STEPS):
            action[:, t] = policy(obs["observation"], obs["desired_goal"])
            result = env.step(action[:, t])
            obs = result.observation
            grip[:, t + 1], block[:, t + 1] = obs["observation"][:, 0:3], obs["achieved_goal"]
    report["fetchbatch_with_numpy_policy"] = _diffs(theirs, meta, action, grip, block) | {
        "success_fetchbatch": int(result.success.sum()), "success_stepper": int(theirs["success"].sum()),
        "success_same_episodes": int((result.success == theirs["success"]).sum())}

    if weld != "native":  # the JAX policy against the numpy one is checked on the native weld
        print(json.dumps(report, indent=1))
        (OUT / f"crosscheck_{name}_{weld}.json").write_text(json.dumps(report, indent=2) + "\n")
        return
    with FetchBatch(scene, n, nthread=1) as env:
        ep = rollout(env, state, starts, goals, np.random.default_rng(0), mode=RolloutMode.DETERMINISTIC)
    goal_rows = np.repeat(goals[:, None], ep.obs.shape[1], axis=1).reshape(-1, 3)
    obs_rows = ep.obs.reshape(-1, ep.obs.shape[-1])
    mine, jax_act = policy(obs_rows, goal_rows), np.asarray(agent.act(state, obs_rows, goal_rows))
    report["ghgg_rollout_with_jax_policy"] = {
        "numpy_policy_on_ghgg_observations": {"rows": int(len(obs_rows)),
                                              "max_abs_diff": float(np.abs(mine - jax_act).max()),
                                              "median_abs_diff": float(np.median(np.abs(mine - jax_act))),
                                              "bitwise_equal_rows": int((mine == jax_act).all(axis=1).sum())},
        **_diffs(theirs, meta, ep.action, ep.obs[:, :, 0:3].astype(np.float64),
                 ep.achieved_goal.astype(np.float64)),
        "success_ghgg": int(ep.success.sum()), "success_stepper": int(theirs["success"].sum()),
        "success_same_episodes": int((ep.success == theirs["success"]).sum()),
        "success_per_bin_ghgg": [float(ep.success[resets["bin"] == k].mean()) for k in range(8)],
        "success_per_bin_stepper": [float(theirs["success"][resets["bin"] == k].mean()) for k in range(8)]}
    print(json.dumps(report, indent=1))
    suffix = "" if weld == "native" else f"_{weld}"
    (OUT / f"crosscheck_{name}{suffix}.json").write_text(json.dumps(report, indent=2) + "\n")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("mode", choices=("export", "policy", "crosscheck"))
    parser.add_argument("run_dir", type=Path, nargs="?", help="policy / crosscheck: a copy of a run dir")
    parser.add_argument("--name", help="policy / crosscheck: short name of the agent, e.g. ghgg-s1")
    parser.add_argument("--weld", choices=("native", "mujoco2"), default="native")
    parser.add_argument("--per-bin", type=int, default=PER_BIN, help=f"export: resets per bin (default {PER_BIN})")
    args = parser.parse_args()
    if args.mode == "export":
        export(args.per_bin)
    elif args.run_dir is None or args.name is None:
        parser.error(f"{args.mode} needs a run dir and --name")
    elif args.mode == "policy":
        export_policy(args.run_dir, args.name)
    else:
        crosscheck(args.run_dir, args.name, args.weld)


if __name__ == "__main__":
    main()
