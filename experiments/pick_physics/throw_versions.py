"""Does a trained FetchPickAndThrow policy's throw land in the same bin under MuJoCo 2.3.7 as under 4.1?
(throw_versions.md)

Self-contained (plain mujoco + numpy, no ghgg, no JAX), so that one file runs in both venvs. It re-implements

- ghgg's env step (ghgg.envs.sim.batch.FetchBatch.step), as results/pick_physics/mujoco_versions.py does;
- ghgg's observation (FetchBatch.observe): the 25 entries gathered from the sensors, velocities x 0.04 s,
  object - gripper differences, and the object's Euler angles from its site axes (Gymnasium's mat2euler);
- ghgg's deterministic policy (ghgg.core.agent.act): float32 inputs, clip((x - mean) / std, -5, 5) for observation
  and goal, the actor MLP (ReLU hidden layers, tanh output), all in float32. Weights and normaliser statistics come
  from throw_versions/policy_<name>.npz (throw_versions_setup.py policy).

All 160 episodes (20 per bin) run in lockstep, as ghgg's rollout runs them: one policy call on the batch of
observations per step, then each env's 20 substeps. Reset states are those of FetchBatch under 4.1
(throw_versions/resets.npz, throw_versions_setup.py export). throw_versions/ is
results/pick_physics/throw_versions/, or $THROW_VERSIONS_DATA (the folder every mode reads and writes).

Modes:
  run      closed loop: the policy on the installed mujoco; writes throw_versions/run_<tag>.npz and .json
           (tag = <agent>_<mujoco version>[_mujoco2weld][_perturbed_<m>]).
  replay   open loop: the actions of an earlier run (--source tag) replayed on the installed mujoco;
           writes throw_versions/replay_<source>_on_<version>[_perturbed_<m>].npz / .json.
  compare  the per-bin table and paired statistics of an agent's runs; writes throw_versions.json.

    .venv/bin/python      experiments/pick_physics/throw_versions.py run --agent ghgg-s1
    /tmp/mj237/bin/python experiments/pick_physics/throw_versions.py run --agent ghgg-s1
    .venv/bin/python      experiments/pick_physics/throw_versions.py run --agent ghgg-s1 --perturb 1e-9
    .venv/bin/python      experiments/pick_physics/throw_versions.py run --agent ghgg-s1 --weld mujoco2
    /tmp/mj237/bin/python experiments/pick_physics/throw_versions.py replay --source ghgg-s1_4.1.0
    .venv/bin/python      experiments/pick_physics/throw_versions.py compare --agents ghgg-s1 hgg-s0
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import platform
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one BLAS thread: the same float32 sums in every run

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

# A sibling script, importable as the folder of the script run is on sys.path: the same env step.
from mujoco_versions import N_SUBSTEPS, STATE_FIELDS, env_step, restore, sensor_range, use_weld  # noqa: E402

RESULTS = Path(__file__).resolve().parents[2] / "results" / "pick_physics"  # where this study's outputs live
DATA = Path(os.environ.get("THROW_VERSIONS_DATA", RESULTS / "throw_versions"))
XML = DATA / "FetchPickAndThrow.xml"

STEPS = 100  # FetchPickAndThrow's max_episode_steps
DISTANCE_THRESHOLD = 0.06  # FetchPickAndThrow's success radius
TABLE_TOP_Z = 0.40
REST_Z = 0.425  # the block's centre resting on the table
RAISED_BY = 0.025  # as ghgg.analysis.diagnostics.RAISED_BY: lifted above the rest height by this much ...
HELD_WITHIN = 0.03  # ... with the grip site this close to the block's centre: held
BIN_X = (1.56, 1.725, 1.89)  # the bins' walls (ghgg.envs.scenes._BIN_WALLS): two rows in x ...
BIN_Y = (0.41, 0.58, 0.75, 0.92, 1.09)  # ... four columns in y; bin k = row * 4 + column, as scene.goal.points
_EPS4 = np.finfo(np.float64).eps * 4.0


def euler_from_axes(axes: np.ndarray) -> np.ndarray:
    """ghgg.envs.sim.batch.euler_from_axes: Gymnasium's mat2euler of the matrix with columns
    axes[..., 0:3, 3:6, 6:9]."""
    m00, m10 = axes[..., 0], axes[..., 1]
    m01, m11 = axes[..., 3], axes[..., 4]
    m02, m12, m22 = axes[..., 6], axes[..., 7], axes[..., 8]
    cy = np.sqrt(m22 * m22 + m12 * m12)
    regular = cy > _EPS4
    euler = np.empty(axes.shape[:-1] + (3,), dtype=np.float64)
    euler[..., 2] = np.where(regular, -np.arctan2(m01, m00), -np.arctan2(-m10, m11))
    euler[..., 1] = -np.arctan2(-m02, cy)
    euler[..., 0] = np.where(regular, -np.arctan2(m12, m22), 0.0)
    return euler


class Env:
    """n Fetch envs on the exported model, stepped and observed as ghgg's FetchBatch does."""

    def __init__(self, xml: Path = XML, n: int = 1, weld: str = "native"):
        self.m = mujoco.MjModel.from_xml_path(str(xml))
        m = self.m
        use_weld(m, weld)
        self.data = [mujoco.MjData(m) for _ in range(n)]

        def sensor(name: str, count: int = 1) -> list[int]:
            return list(sensor_range(m, name, count))

        self.s_link_pos = sensor("gripper_link_pos")
        self.s_link_quat = sensor("gripper_link_quat")
        self.s_axes = sensor("object_axes", 3)
        # FetchBatch._observation_gather: entries 11:14 are placeholders for the Euler angles
        self.gather = np.array(sensor("grip_pos") + sensor("object_pos") + sensor("object_pos")
                               + sensor("finger_qpos", 2) + sensor("object_pos") + sensor("object_linvel")
                               + sensor("object_angvel") + sensor("grip_linvel") + sensor("finger_qvel", 2))
        self.step_time = N_SUBSTEPS * m.opt.timestep
        self.scale = np.array([1.0] * 14 + [self.step_time] * 11)
        self.act_qadr = np.array([m.jnt_qposadr[m.actuator_trnid[i, 0]] for i in range(m.nu)])
        self.obj_qadr = int(m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "object0:joint")])
        self.link = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "robot0:gripper_link")
        self.quat0 = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))

    def reset(self, resets: dict, perturb: float = 0.0) -> np.ndarray:
        """Env i gets reset state i; perturb moves every block start in x (the chaos reference)."""
        m = self.m
        for i, d in enumerate(self.data):
            restore(m, d, resets, i, self.obj_qadr, perturb)
            self.quat0[i] = d.xquat[self.link]
        return self.observe()

    def step(self, actions: np.ndarray) -> np.ndarray:
        for d, a in zip(self.data, actions):
            env_step(self.m, d, a, self.s_link_pos, self.s_link_quat, self.act_qadr)
        return self.observe()

    def observe(self) -> np.ndarray:
        sd = np.stack([d.sensordata for d in self.data])
        obs = np.take(sd, self.gather, axis=1)
        obs *= self.scale
        obs[:, 6:9] -= obs[:, 0:3]
        obs[:, 14:17] -= obs[:, 20:23]
        obs[:, 11:14] = euler_from_axes(sd[:, self.s_axes])
        return obs

    def tilt(self) -> np.ndarray:
        """(n,) degrees the gripper has turned from its reset orientation (the weld's give)."""
        q = np.stack([d.xquat[self.link] for d in self.data])
        return 2 * np.degrees(np.arccos(np.minimum(1.0, np.abs(np.einsum("ij,ij->i", q, self.quat0)))))

    def warnings(self) -> np.ndarray:
        return np.array([sum(int(w.number) for w in d.warning) for d in self.data])


class Policy:
    """ghgg.core.agent.act in numpy float32."""

    def __init__(self, path: Path):
        with np.load(path) as f:
            p = {k: f[k] for k in f.files}
        self.layers = [(p[f"w{k}"], p[f"b{k}"]) for k in range(int(p["layers"]))]
        self.obs_mean, self.obs_std = p["obs_mean"], p["obs_std"]
        self.goal_mean, self.goal_std = p["goal_mean"], p["goal_std"]
        self.clip = p["norm_clip"]
        self.iteration, self.run, self.method = int(p["iteration"]), str(p["run"]), str(p["method"])

    def __call__(self, obs: np.ndarray, goal: np.ndarray) -> np.ndarray:
        o = np.clip((obs.astype(np.float32) - self.obs_mean) / self.obs_std, -self.clip, self.clip)
        g = np.clip((goal.astype(np.float32) - self.goal_mean) / self.goal_std, -self.clip, self.clip)
        x = np.concatenate([o, g], axis=-1)
        for w, b in self.layers[:-1]:
            x = np.maximum(x @ w + b, np.float32(0.0))
        w, b = self.layers[-1]
        return np.tanh(x @ w + b)

    def digest(self) -> str:
        """sha256 of the actions on fixed inputs: equal digests in two venvs mean the same policy function."""
        rng = np.random.default_rng(0)
        obs = self.obs_mean + self.obs_std * rng.standard_normal((160, len(self.obs_mean)))
        goal = self.goal_mean + self.goal_std * rng.standard_normal((160, len(self.goal_mean)))
        return hashlib.sha256(self(obs, goal).tobytes()).hexdigest()[:16]


def load_resets() -> dict:
    with np.load(DATA / "resets.npz") as f:
        return {k: f[k] for k in f.files}


def run_tag(agent: str, version: str, weld: str, perturb: float) -> str:
    return (f"{agent}_{version}" + ("_mujoco2weld" if weld == "mujoco2" else "")
            + (f"_perturbed_{perturb:g}" if perturb else ""))


def bin_of(points: np.ndarray) -> np.ndarray:
    """Which bin (0-7) each point [..., 3] lies in (inside the walls' span, below their top), or -1."""
    p = np.asarray(points)
    row = np.digitize(p[..., 0], BIN_X) - 1  # 0 or 1 inside
    col = np.digitize(p[..., 1], BIN_Y) - 1  # 0..3 inside
    inside = (row >= 0) & (row < 2) & (col >= 0) & (col < 4) & (p[..., 2] < 0.50)
    return np.where(inside, row * 4 + col, -1)


def outcomes(grip: np.ndarray, block: np.ndarray, goal: np.ndarray, tilt: np.ndarray | None = None) -> dict:
    """Per episode: success, landing point and bin, where the block was last held (as
    ../pick_and_throw/throw_bins.py), and the gripper's largest tilt."""
    held = (block[..., 2] > REST_Z + RAISED_BY) & (np.linalg.norm(grip - block, axis=-1) < HELD_WITHIN)
    last = np.array([np.flatnonzero(h)[-1] if h.any() else -1 for h in held])
    last_held = np.where((last >= 0)[:, None], block[np.arange(len(block)), np.maximum(last, 0)], np.nan)
    final = block[:, -1]
    return {"success": np.linalg.norm(final - goal, axis=-1) < DISTANCE_THRESHOLD, "final_block": final,
            "landed_bin": bin_of(final), "last_held_step": last, "last_held_block": last_held,
            "grip_x_max": grip[:, :, 0].max(axis=1), "goal_distance": np.linalg.norm(final - goal, axis=-1),
            "tilt_max": np.full(len(block), np.nan) if tilt is None else tilt.max(axis=1)}


def per_bin(o: dict, bins: np.ndarray, points: np.ndarray) -> list[dict]:
    rows = []
    for k, point in enumerate(points):
        s = bins == k
        lh = o["last_held_block"][s, 0]
        rows.append({
            "bin": k, "goal": np.round(point, 4).tolist(), "episodes": int(s.sum()),
            "success": float(o["success"][s].mean()),
            "landed_in_goal_bin": float((o["landed_bin"][s] == k).mean()),
            "final_block_median": np.round(np.median(o["final_block"][s], axis=0), 3).tolist(),
            "goal_distance_median": round(float(np.median(o["goal_distance"][s])), 4),
            "grip_x_max_median": round(float(np.median(o["grip_x_max"][s])), 3),
            "last_held_block_x_median": round(float(np.nanmedian(lh)), 3) if np.isfinite(lh).any() else None,
            "last_held_step_median": float(np.median(o["last_held_step"][s])),
            "tilt_max_deg_median": round(float(np.median(o["tilt_max"][s])), 2),
        })
    return rows


def traj_digest(x: np.ndarray) -> str:
    """sha256 of a float64 trajectory: the crosscheck compares trajectories bit for bit without storing them."""
    return hashlib.sha256(np.ascontiguousarray(x, dtype=np.float64).tobytes()).hexdigest()


def _save(name: str, meta: dict, action, grip, block, tilt, warn, resets) -> None:
    """Small outputs only: the actions, per-episode outcomes, and digests of the full grip / block paths."""
    o = outcomes(grip, block, resets["goal"], tilt)
    meta = meta | {"mujoco": mujoco.__version__, "python": platform.python_version(), "numpy": np.__version__,
                   "episodes": len(block), "success": float(o["success"].mean()),
                   "episodes_with_mujoco_warnings": int((warn > 0).sum()),
                   "sha256_grip": traj_digest(grip), "sha256_block": traj_digest(block),
                   "bins": per_bin(o, resets["bin"], resets["points"])}
    np.savez_compressed(DATA / f"{name}.npz", action=action, warnings=warn,
                        **{k: v for k, v in o.items()})
    (DATA / f"{name}.json").write_text(json.dumps(meta, indent=1) + "\n")
    print(f"{name}: success {meta['success']:.3f}; per bin "
          f"{[b['success'] for b in meta['bins']]}; warnings in {meta['episodes_with_mujoco_warnings']} episodes")


def closed_loop(policy: Policy, resets: dict, weld: str, perturb: float = 0.0, xml: Path = XML) -> tuple:
    """The policy on every reset of `resets` for STEPS steps: (action, grip, block, tilt, MuJoCo warnings)."""
    n = len(resets["goal"])
    env = Env(xml, n=n, weld=weld)
    goal = resets["goal"]
    obs = env.reset(resets, perturb)
    action = np.empty((n, STEPS, 4), np.float32)
    grip = np.empty((n, STEPS + 1, 3))
    block = np.empty((n, STEPS + 1, 3))
    tilt = np.zeros((n, STEPS + 1))
    grip[:, 0], block[:, 0] = obs[:, 0:3], obs[:, 3:6]
    for t in range(STEPS):
        action[:, t] = policy(obs, goal)
        obs = env.step(action[:, t])
        grip[:, t + 1], block[:, t + 1], tilt[:, t + 1] = obs[:, 0:3], obs[:, 3:6], env.tilt()
    return action, grip, block, tilt, env.warnings()


def run(agent: str, weld: str, perturb: float) -> None:
    resets = load_resets()
    policy = Policy(DATA / f"policy_{agent}.npz")
    start = time.process_time()
    action, grip, block, tilt, warn = closed_loop(policy, resets, weld, perturb)
    tag = run_tag(agent, mujoco.__version__, weld, perturb)
    _save(f"run_{tag}", {"mode": "closed loop", "tag": tag, "agent": agent, "run": policy.run,
                         "iteration": policy.iteration, "policy_digest": policy.digest(), "weld": weld,
                         "perturb_block_x_m": perturb,
                         "cpu_s": time.process_time() - start}, action, grip, block, tilt, warn, resets)


def replay(source: str, weld: str, perturb: float) -> None:
    """The source run's actions, open loop: how far the physics alone takes the block from where it went there."""
    resets = load_resets()
    with np.load(DATA / f"run_{source}.npz") as f:
        src_action, src_final = f["action"], f["final_block"]
    n = len(src_action)
    env = Env(n=n, weld=weld)
    start = time.process_time()
    obs = env.reset(resets, perturb)
    grip = np.empty((n, STEPS + 1, 3))
    block = np.empty((n, STEPS + 1, 3))
    tilt = np.zeros((n, STEPS + 1))
    grip[:, 0], block[:, 0] = obs[:, 0:3], obs[:, 3:6]
    for t in range(STEPS):
        obs = env.step(src_action[:, t])
        grip[:, t + 1], block[:, t + 1], tilt[:, t + 1] = obs[:, 0:3], obs[:, 3:6], env.tilt()
    apart = np.linalg.norm(block[:, -1] - src_final, axis=-1)
    name = f"replay_{source}_on_{mujoco.__version__}" + ("_mujoco2weld" if weld == "mujoco2" else "") + \
        (f"_perturbed_{perturb:g}" if perturb else "")
    _save(name, {"mode": "open-loop replay", "tag": name, "source": source, "weld": weld,
                 "perturb_block_x_m": perturb, "cpu_s": time.process_time() - start,
                 "landing_apart_from_source_m": {
                     "median": float(np.median(apart)), "p90": float(np.percentile(apart, 90)),
                     "max": float(apart.max()), "over_1cm": int((apart > 0.01).sum()),
                     "over_6cm": int((apart > 0.06).sum()),
                     "per_bin_median": [round(float(np.median(apart[resets["bin"] == k])), 4) for k in range(8)]}},
          src_action, grip, block, tilt, env.warnings(), resets)


REACH_Y = (0.4875, 0.6625, 0.8375, 1.0125)  # the bins' columns
REACH_Z = (0.45, 0.50, 0.55, 0.60, 0.65, 0.70, 0.75)


def reach(weld: str, steps: int = 150) -> None:
    """How far the grip site gets in +x at each bin column and height: contacts off, a P controller (gain 20 per
    metre, as ghgg.envs.scripted) toward x = 2.1 at fixed y, z, fingers closed, from reset 0's arm. Beyond some x the
    arm cannot follow the mocap with the gripper held upright; how far it gets depends on how much the weld lets
    the gripper tilt."""
    resets = load_resets()
    targets = np.array([(2.1, y, z) for y in REACH_Y for z in REACH_Z])
    n = len(targets)
    env = Env(n=n, weld=weld)
    env.m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    one = {k: np.repeat(v[:1], n, axis=0) for k, v in resets.items() if k in (*STATE_FIELDS, "time")}
    obs = env.reset(one)
    x_max = obs[:, 0].copy()
    for _ in range(steps):
        move = np.clip((targets - obs[:, 0:3]) * 20.0, -1.0, 1.0)
        obs = env.step(np.concatenate([move, -np.ones((n, 1))], axis=1))
        x_max = np.maximum(x_max, obs[:, 0])
    m = env.m
    limited = []
    for d in env.data:  # arm joints at (within 1 mrad of) a limit at the end
        at = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(m.njnt)
              if m.jnt_limited[j] and m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE
              and min(abs(d.qpos[m.jnt_qposadr[j]] - m.jnt_range[j, 0]),
                      abs(d.qpos[m.jnt_qposadr[j]] - m.jnt_range[j, 1])) < 1e-3]
        limited.append(at)
    tag = f"reach_{mujoco.__version__}" + ("_mujoco2weld" if weld == "mujoco2" else "")
    grid = {f"y={y}": {f"z={z}": {"x_max": round(float(x_max[i * len(REACH_Z) + k]), 4),
                                   "z_end": round(float(obs[i * len(REACH_Z) + k, 2]), 4),
                                   "tilt_end_deg": round(float(env.tilt()[i * len(REACH_Z) + k]), 2),
                                   "joints_at_limit": limited[i * len(REACH_Z) + k]}
                       for k, z in enumerate(REACH_Z)} for i, y in enumerate(REACH_Y)}
    out = {"tag": tag, "mujoco": mujoco.__version__, "weld": weld, "steps": steps, "contacts": "off",
           "far_bin_centre_x": 1.8125, "far_bin_near_wall_x": 1.725, "grid": grid}
    (DATA / f"{tag}.json").write_text(json.dumps(out, indent=1) + "\n")
    print(tag)
    for y in REACH_Y:
        print(f"  y={y}: x_max " + " ".join(f"z{z}:{grid[f'y={y}'][f'z={z}']['x_max']:.3f}"
                                           f"({grid[f'y={y}'][f'z={z}']['tilt_end_deg']:.0f}deg)" for z in REACH_Z))


# --------------------------------------------------------------------------------------------- comparison

def _paired(a: dict, b: dict, bins: np.ndarray) -> dict:
    sa, sb = a["success"], b["success"]
    apart = np.linalg.norm(a["final_block"] - b["final_block"], axis=-1)
    release = np.linalg.norm(a["last_held_block"] - b["last_held_block"], axis=-1)
    far = bins >= 4
    return {"success_both": int((sa & sb).sum()), "success_only_first": int((sa & ~sb).sum()),
            "success_only_second": int((~sa & sb).sum()), "success_neither": int((~sa & ~sb).sum()),
            "landing_apart_median_m": round(float(np.median(apart)), 4),
            "landing_apart_over_6cm": int((apart > 0.06).sum()),
            "landing_apart_median_far_bins_m": round(float(np.median(apart[far])), 4),
            "release_point_apart_median_m": round(float(np.nanmedian(release)), 4),
            "actions_identical_episodes": int((a["action"] == b["action"]).all(axis=(1, 2)).sum())}


def compare(agents: list[str], out: Path) -> None:
    resets = load_resets()
    bins, points = resets["bin"], resets["points"]
    result = {"question": "does a throw that lands in a bin under MuJoCo 4.1 land there under MuJoCo 2.3.7?",
              "episodes": int(len(bins)), "per_bin_episodes": int((bins == 0).sum()),
              "bins": points.tolist(), "far_bins": [4, 5, 6, 7], "agents": {}}
    for agent in agents:
        tags = sorted(p.stem[len("run_"):] for p in DATA.glob(f"run_{agent}_*.json"))
        runs, table = {}, {}
        for tag in tags:
            meta = json.loads((DATA / f"run_{tag}.json").read_text())
            with np.load(DATA / f"run_{tag}.npz") as f:
                r = {k: f[k] for k in f.files}
            runs[tag] = r
            table[tag] = {"success": meta["success"], "iteration": meta["iteration"],
                          "episodes_with_mujoco_warnings": meta["episodes_with_mujoco_warnings"],
                          "success_per_bin": [b["success"] for b in meta["bins"]],
                          "landed_in_goal_bin_per_bin": [b["landed_in_goal_bin"] for b in meta["bins"]],
                          "last_held_block_x_median_per_bin": [b["last_held_block_x_median"] for b in meta["bins"]],
                          "grip_x_max_median_per_bin": [b["grip_x_max_median"] for b in meta["bins"]],
                          "tilt_max_deg_median_per_bin": [b["tilt_max_deg_median"] for b in meta["bins"]],
                          "final_block_median_per_bin": [b["final_block_median"] for b in meta["bins"]],
                          "cpu_s": round(meta["cpu_s"], 1)}
        base = f"{agent}_4.1.0"
        paired = {f"{base} vs {t}": _paired(runs[base], runs[t], bins) for t in tags if t != base}
        old, emulated = f"{agent}_2.3.7", f"{agent}_4.1.0_mujoco2weld"
        if old in runs and emulated in runs:  # does 4.1 with the 2.x weld behave like 2.3.7?
            paired[f"{emulated} vs {old}"] = _paired(runs[emulated], runs[old], bins)
        replays = {}
        for p in sorted(DATA.glob(f"replay_{agent}_*.json")):
            meta = json.loads(p.read_text())
            replays[meta["tag"]] = {"success": meta["success"],
                                    "success_per_bin": [b["success"] for b in meta["bins"]],
                                    "landing_apart_from_source_m": meta["landing_apart_from_source_m"]}
        result["agents"][agent] = {"runs": table, "paired": paired, "open_loop_replays": replays}
        print(f"\n{agent}: success per bin (bins 0-3 near row, 4-7 far row)")
        for tag in tags:
            print(f"  {tag:40s} {table[tag]['success']:.3f}  " +
                  " ".join(f"{v:.2f}" for v in table[tag]["success_per_bin"]) +
                  f"   release x: {table[tag]['last_held_block_x_median_per_bin']}")
        for k, v in paired.items():
            print(f"  {k}: {v}")
        for k, v in replays.items():
            print(f"  {k}: success {v['success']:.3f} {v['success_per_bin']} apart {v['landing_apart_from_source_m']}")
    result["crosschecks_under_4.1"] = {}
    for p in sorted(DATA.glob("crosscheck_*.json")):
        c = json.loads(p.read_text())
        entry = {"fetchbatch_with_numpy_policy": {
            k: v for k, v in c["fetchbatch_with_numpy_policy"].items() if "bitwise" in k or "success" in k}}
        if "ghgg_rollout_with_jax_policy" in c:
            j = c["ghgg_rollout_with_jax_policy"]
            entry["ghgg_rollout_with_jax_policy"] = {
                "numpy_vs_jax_action_on_same_obs_max_abs": j["numpy_policy_on_ghgg_observations"]["max_abs_diff"],
                **{k: j[k] for k in ("success_ghgg", "success_stepper", "success_same_episodes")}}
        result["crosschecks_under_4.1"][p.stem[len("crosscheck_"):]] = entry
    result["reach_contact_free"] = {}
    for p in sorted(DATA.glob("reach_*.json")):
        r = json.loads(p.read_text())
        result["reach_contact_free"][r["tag"]] = {
            y: {"x_max": [v["x_max"] for v in row.values()], "tilt_end_deg": [v["tilt_end_deg"] for v in row.values()]}
            for y, row in r["grid"].items()} | {"z": list(REACH_Z)}
    out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"wrote {out}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="mode", required=True)
    for mode in ("run", "replay"):
        p = sub.add_parser(mode)
        if mode == "run":
            p.add_argument("--agent", required=True, help="policy_<agent>.npz")
        else:
            p.add_argument("--source", required=True, help="tag of the run whose actions are replayed")
        p.add_argument("--weld", choices=("native", "mujoco2"), default="native",
                       help="mujoco2: MuJoCo 2.x's weld, as ghgg's scene field gripper_weld = \"mujoco2\"")
        p.add_argument("--perturb", type=float, default=0.0, help="move every block start by this much in x (m)")
    p = sub.add_parser("reach")
    p.add_argument("--weld", choices=("native", "mujoco2"), default="native")
    p = sub.add_parser("compare")
    p.add_argument("--agents", nargs="+", required=True)
    p.add_argument("--out", type=Path, default=RESULTS / "throw_versions.json")
    args = parser.parse_args()
    if args.mode == "run":
        run(args.agent, args.weld, args.perturb)
    elif args.mode == "replay":
        replay(args.source, args.weld, args.perturb)
    elif args.mode == "reach":
        reach(args.weld)
    else:
        compare(args.agents, args.out)


if __name__ == "__main__":
    main()
