"""How far can a scripted throw get the block on FetchPickAndThrow, under MuJoCo 2.x's stiff weld and under ours?

See results/pick_physics/throw_reach.md. Every episode is a training episode: ghgg's FetchBatch (mujoco 4.1), its
normal reset (settled arm, object start drawn as ../pick_and_throw/throw_bins.py draws them:
FETCH_PICK_AND_THROW.sample_object_starts), the goal set to one bin's point, exactly 100 steps, success = block
within 6 cm of the goal after step 100.

The throw (class `Throw`, batched, each env with its own parameters):
  1. grasp and lift: ghgg.envs.scripted.PickAndPlace, imported unchanged, until it has lifted the block
     (its phase reaches CARRY);
  2. POSITION: P-control (as PickAndPlace, full action at 5 cm error) to the swing start
     (start_x, 0.75 + start_y * (goal_y - 0.75), carry_z), fingers closed;
  3. SWING: full speed (max-norm 1 action in x-y) towards the aim point (goal_x + aim_dx, goal_y) and `up` in z
     (action z in [-1, 1]), fingers closed, until the grip site passes release_x, or the arm stalls at its reach
     (x gain < 5 mm in a step after 3 swing steps), or 15 swing steps;
  4. RELEASE: fingers open (+1), the swing action goes on for `follow` more steps;
  5. DONE: fingers open, gripper backs off (action (-0.5, 0, +0.5)) so it does not touch the flying block.

Modes (run from /work/main). The intermediate files go to $THROW_REACH_OUT (default /tmp/throw_reach);
only `report` writes into the repository (throw_reach.json).
  sweep    --weld mujoco2|mujoco3 [--bins ...] [--starts 1]: the coarse grid GRID (540 parameter sets), every
           set for every bin on --starts object starts (seed 1); per episode: success, landing point, release
           point and velocity, how far the block flies (x_at_clear). One sweep_<weld>_bin<k>.npz per bin.
  refine   the same with the finer grid REFINE around the farthest mujoco2 throws (run for bins 5 6).
  bounce   the same with the grid BOUNCE around the one far-row success of refine (run for bins 4-7, 2 starts).
  probe    a quick look at 64 episodes (development only).
  best     --weld ...: per bin, the --top (6) best parameter sets of that bin's sweep / refine / bounce files,
           each re-run on the bin's 20 object starts of throw_bins.py (seed 0); the best of them per bin also on
           20 held-out starts (seed 2). Also the farthest-landing set, on 20 starts. -> best_<weld>.json.
  report   throw_reach.json from all of it (both welds).

Exactly what throw_reach.md reports (about 25 minutes of one niced core in all):

    P=experiments/pick_physics/throw_reach.py; V="nice -n 10 .venv/bin/python"
    $V $P sweep --weld mujoco2; $V $P sweep --weld mujoco3
    $V $P refine --weld mujoco2 --bins 5 6
    $V $P bounce --weld mujoco2 --bins 4 5 6 7 --starts 2
    $V $P best --weld mujoco2; $V $P best --weld mujoco3
    $V $P report
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import time
from pathlib import Path

import numpy as np

from ghgg.envs.scenes import FETCH_PICK_AND_THROW, GripperWeld
from ghgg.envs.scripted import GAIN, Phase, PickAndPlace
from ghgg.envs.sim.batch import FetchBatch

RESULTS = Path(__file__).resolve().parents[2] / "results" / "pick_physics"  # where throw_reach.json lives
# Intermediate files (per-episode outcomes of each search, the best_<weld>.json re-runs) go to a scratch folder;
# only throw_reach.json, the summary `report` writes, belongs in the repository.
OUT = Path(os.environ.get("THROW_REACH_OUT", "/tmp/throw_reach"))
STEPS = FETCH_PICK_AND_THROW.max_episode_steps  # 100
POINTS = np.asarray(FETCH_PICK_AND_THROW.goal.points, float)  # bins 0-3 near row, 4-7 far row
FIRST_WALL_X = 1.56
LAND_Z = 0.45  # block centre at or below this: it is down in a bin (floor rest 0.425, wall tops 0.50)
OPEN, CLOSED = 1.0, -1.0

# Throw parameters, each a column of the parameter table [N, 7].
PARAMS = ("carry_z", "start_x", "start_y", "up", "aim_dx", "release_x", "follow")
# The coarse grid (sweep). start_y: 0 = centre line y 0.75, 1 = the goal's y. aim_dx shifts the aim point in x
# (it sets the swing's direction in x-y). release_x 9 = never by x: release when the arm stalls at its reach.
GRID = {
    "carry_z": (0.65, 0.75, 0.85, 0.95, 1.05),
    "start_x": (1.15,),
    "start_y": (0.0, 1.0),
    "up": (0.0, 0.5, 1.0),
    "aim_dx": (0.0,),
    "release_x": (1.36, 1.40, 1.44, 1.48, 1.52, 1.56, 1.62, 1.68, 9.0),
    "follow": (1, 3),
}

# A finer grid around the farthest mujoco2 throws of the sweep, for the far row's middle bins (refine mode).
REFINE = {
    "carry_z": (0.70, 0.75, 0.80, 0.85, 0.90),
    "start_x": (1.05, 1.20),
    "start_y": (0.0, 1.0),
    "up": (0.25, 0.5, 0.75, 1.0),
    "aim_dx": (0.0,),
    "release_x": (1.34, 1.37, 1.40, 1.43, 1.46, 1.49, 1.52),
    "follow": (1,),
}

# Around the one far-row success of the refine (bin 5): the block, thrown low and flat, strikes the top of the
# first wall (x 1.56), skips on at about 1 m/s and slides over the middle wall into the far row (bounce mode).
BOUNCE = {
    "carry_z": (0.66, 0.68, 0.70, 0.72, 0.74),
    "start_x": (1.05,),
    "start_y": (1.0,),
    "up": (0.15, 0.20, 0.25, 0.30, 0.35),
    "aim_dx": (0.0,),
    "release_x": (1.38, 1.39, 1.40, 1.41, 1.42, 1.43),
    "follow": (1,),
}
GRIDS = {"sweep": GRID, "refine": REFINE, "bounce": BOUNCE}


def scene_for(weld: str):
    return FETCH_PICK_AND_THROW.replace(gripper_weld=GripperWeld(weld))


class Throw:
    """Grasp and lift (PickAndPlace), then swing and let go; params [N, 7] in PARAMS order."""

    POSITION, SWING, RELEASE, DONE = 1, 2, 3, 4

    def __init__(self, scene, params: np.ndarray):
        n = len(params)
        self.p = {name: params[:, k] for k, name in enumerate(PARAMS)}
        self.pick = PickAndPlace(scene, n)
        self.phase = np.zeros(n, np.int64)  # 0: PickAndPlace is in charge
        self.timer = np.zeros(n, np.int64)
        self.swing_action = np.zeros((n, 3))
        self.previous_x = np.full(n, np.nan)
        self.release_step = np.full(n, -1)
        self.release_pos = np.full((n, 3), np.nan)
        self.release_vel = np.full((n, 3), np.nan)  # block velocity (m/s) at the release step
        self.t = 0

    def __call__(self, obs: np.ndarray, goal: np.ndarray) -> np.ndarray:
        grip, block = obs[:, 0:3], obs[:, 3:6]
        p = self.p
        action = self.pick(obs, goal)  # advances the pick's phases too
        lifted = (self.phase == 0) & (self.pick.phase >= Phase.CARRY)
        self.phase[lifted], self.timer[lifted] = self.POSITION, 0

        start = np.stack([p["start_x"], 0.75 + p["start_y"] * (goal[:, 1] - 0.75), p["carry_z"]], axis=1)
        pos = self.phase == self.POSITION
        err = start - grip
        action[pos, :3] = np.clip(err[pos] * GAIN, -1.0, 1.0)
        action[pos, 3] = CLOSED
        speed = np.linalg.norm(obs[:, 20:23], axis=1)  # grip displacement per step
        arrived = pos & (((np.linalg.norm(err, axis=1) < 0.015) & (speed < 0.005)) | (self.timer >= 25))
        self.phase[arrived], self.timer[arrived] = self.SWING, 0

        sw = self.phase == self.SWING
        aim = np.stack([goal[:, 0] + p["aim_dx"], goal[:, 1]], axis=1) - grip[:, :2]
        aim /= np.maximum(np.abs(aim).max(axis=1, keepdims=True), 1e-9)  # max-norm 1: full speed
        swing = np.concatenate([aim, p["up"][:, None]], axis=1)
        self.swing_action[sw] = swing[sw]
        gain = grip[:, 0] - self.previous_x
        stalled = (self.timer >= 3) & (gain < 0.005)
        go = sw & ((grip[:, 0] >= p["release_x"]) | stalled | (self.timer >= 15))
        self.phase[go], self.timer[go] = self.RELEASE, 0
        self.release_step[go], self.release_pos[go] = self.t, block[go]
        self.release_vel[go] = (obs[go, 14:17] + obs[go, 20:23]) / FETCH_PICK_AND_THROW.step_time
        sw = self.phase == self.SWING
        action[sw, :3], action[sw, 3] = self.swing_action[sw], CLOSED

        rel = self.phase == self.RELEASE
        action[rel, :3], action[rel, 3] = self.swing_action[rel], OPEN
        done = rel & (self.timer >= p["follow"])
        self.phase[done] = self.DONE
        rel = self.phase == self.RELEASE
        action[rel, :3] = self.swing_action[rel]
        d = self.phase == self.DONE
        action[d, :3], action[d, 3] = (-0.5, 0.0, 0.5), OPEN

        self.timer += 1
        self.previous_x = grip[:, 0].copy()
        self.t += 1
        return action


CLEAR_Z = 0.525  # block centre height at which its bottom is level with the bin walls' tops (0.50)


def x_at_clear(block: np.ndarray, release_step: np.ndarray) -> np.ndarray:
    """[N] x of the block where, falling after its release, its centre first comes down to CLEAR_Z (linear
    interpolation between steps): how far the throw carries at wall-top height, whatever it hits later.
    To clear the middle wall (x 1.715-1.735) into the far row this must be about >= 1.76. NaN: never."""
    n, t1 = block.shape[0], block.shape[1]
    t = np.arange(t1)[None]
    z = block[:, :, 2]
    falling = np.zeros_like(z, bool)
    falling[:, 1:] = (z[:, 1:] <= CLEAR_Z) & (z[:, :-1] > CLEAR_Z)
    falling &= (t > (release_step[:, None] + 1)) & (release_step[:, None] >= 0)
    first = np.where(falling.any(axis=1), falling.argmax(axis=1), -1)
    out = np.full(n, np.nan)
    i = np.flatnonzero(first > 0)
    a, b = block[i, first[i] - 1], block[i, first[i]]
    w = (a[:, 2] - CLEAR_Z) / (a[:, 2] - b[:, 2])
    out[i] = a[:, 0] + w * (b[:, 0] - a[:, 0])
    return out


def run_episodes(weld: str, params: np.ndarray, goals: np.ndarray, starts: np.ndarray, chunk: int = 512) -> dict:
    """Training episodes (reset with the given starts and goals, 100 steps) under the throw; per env outcomes."""
    scene = scene_for(weld)
    out = {k: [] for k in ("success", "final", "land", "land_step", "release_step", "release_pos", "release_vel",
                           "grip_x_max", "block_z_max", "final_dist", "block_x_max", "x_at_clear")}
    for lo in range(0, len(params), chunk):
        sl = slice(lo, lo + chunk)
        n = len(params[sl])
        with FetchBatch(scene, n, nthread=1) as env:
            obs = env.reset(object_positions=starts[sl], goals=goals[sl])
            ctl = Throw(scene, params[sl])
            block = np.empty((n, STEPS + 1, 3))
            grip_x = np.empty((n, STEPS + 1))
            block[:, 0], grip_x[:, 0] = obs["achieved_goal"], obs["observation"][:, 0]
            for t in range(STEPS):
                result = env.step(ctl(obs["observation"], obs["desired_goal"]))
                obs = result.observation
                block[:, t + 1], grip_x[:, t + 1] = obs["achieved_goal"], obs["observation"][:, 0]
        down = (block[:, :, 0] > FIRST_WALL_X) & (block[:, :, 2] <= LAND_Z)
        first = np.where(down.any(axis=1), down.argmax(axis=1), -1)
        land = np.where((first >= 0)[:, None], block[np.arange(n), np.maximum(first, 0)], np.nan)
        out["success"].append(result.success)
        out["final"].append(block[:, -1])
        out["final_dist"].append(np.linalg.norm(block[:, -1] - goals[sl], axis=1))
        out["land"].append(land)
        out["land_step"].append(first)
        out["release_step"].append(ctl.release_step)
        out["release_pos"].append(ctl.release_pos)
        out["release_vel"].append(ctl.release_vel)
        out["grip_x_max"].append(grip_x.max(axis=1))
        out["block_z_max"].append(block[:, :, 2].max(axis=1))
        out["block_x_max"].append(block[:, :, 0].max(axis=1))
        out["x_at_clear"].append(x_at_clear(block, ctl.release_step))
    return {k: np.concatenate(v) for k, v in out.items()}


def grid_params(grid: dict = GRID) -> np.ndarray:
    return np.array(list(itertools.product(*(grid[k] for k in PARAMS))), float)


def sweep(weld: str, bins: list[int], n_starts: int, seed: int, prefix: str = "sweep") -> None:
    OUT.mkdir(exist_ok=True)
    combos = grid_params(GRIDS[prefix])
    starts0 = FETCH_PICK_AND_THROW.sample_object_starts(np.random.default_rng(seed), n_starts)
    for k in bins:  # every (combo, start) for bin k; one file per bin
        c, s = np.meshgrid(np.arange(len(combos)), np.arange(n_starts), indexing="ij")
        c, s = c.ravel(), s.ravel()
        t0 = time.time()
        r = run_episodes(weld, combos[c], np.tile(POINTS[k], (len(c), 1)), starts0[s])
        wall = time.time() - t0
        np.savez_compressed(OUT / f"{prefix}_{weld}_bin{k}.npz", bin=k, combo=c, start=s, combos=combos,
                            starts=starts0, seed=seed, **r)
        print(f"{prefix} {weld} bin {k}: {len(c)} episodes in {wall:.0f} s; success {r['success'].mean():.3f}; "
              f"farthest landing x {np.nanmax(r['land'][:, 0]):.3f}; lifted {(r['block_z_max'] > 0.5).mean():.2f}",
              flush=True)


PER_BIN = 20  # evaluation episodes per bin
EVAL_SEED = 0  # throw_bins.py's starts: sample_object_starts(default_rng(0), 160), bin k gets rows 20k..20k+19
HELDOUT_SEED = 2  # a second, unseen set of 20 starts per bin for the chosen parameters


def bin_starts(seed: int) -> np.ndarray:
    """[8, 20, 3] object starts as throw_bins.py draws them for 20 episodes per bin."""
    rng = np.random.default_rng(seed)
    return FETCH_PICK_AND_THROW.sample_object_starts(rng, PER_BIN * len(POINTS)).reshape(len(POINTS), PER_BIN, 3)


def load_sweep(weld: str, prefix: str = "sweep") -> list[dict]:
    return [dict(np.load(OUT / f"{prefix}_{weld}_bin{k}.npz")) for k in range(len(POINTS))]


def _summary(r: dict, sl: slice) -> dict:
    land = r["land"][sl]
    ok = np.isfinite(land[:, 0])
    return {"success": float(r["success"][sl].mean()), "n": int(sl.stop - sl.start),
            "landed_beyond_wall": int(ok.sum()),
            "land_x_median": float(np.median(land[ok, 0])) if ok.any() else None,
            "land_x_min_max": [float(land[ok, 0].min()), float(land[ok, 0].max())] if ok.any() else None,
            "land_xy_std": np.round(land[ok, :2].std(axis=0), 4).tolist() if ok.sum() > 1 else None,
            "final_dist_median": float(np.median(r["final_dist"][sl])),
            "final_median": np.round(np.median(r["final"][sl], axis=0), 3).tolist(),
            "release_x_median": float(np.nanmedian(r["release_pos"][sl, 0])),
            "release_z_median": float(np.nanmedian(r["release_pos"][sl, 2])),
            "release_vx_median": float(np.nanmedian(r["release_vel"][sl, 0])),
            "grip_x_max_median": float(np.median(r["grip_x_max"][sl])),
            "lifted": int((r["block_z_max"][sl] > 0.5).sum())}


def best(weld: str, top: int) -> None:
    """Per bin: the `top` parameter sets of the sweep, refine and bounce files of that bin (successes first, then
    by final distance to the goal, each averaged over the file's starts) on the 20 throw_bins.py starts of that
    bin; the best of them (most successes) also on 20 held-out starts. Plus the farthest-landing parameter set of
    all those files, on the 20 starts of its bin, for the landing spread."""
    ev, held = bin_starts(EVAL_SEED), bin_starts(HELDOUT_SEED)
    chosen, far = [], (-np.inf, None, None)
    for k in range(len(POINTS)):
        cands = []  # (score, params)
        for prefix in GRIDS:
            f = OUT / f"{prefix}_{weld}_bin{k}.npz"
            if not f.exists():
                continue
            sw = np.load(f)
            combos = sw["combos"]
            score = sw["final_dist"] - sw["success"]
            mean = np.bincount(sw["combo"], score, len(combos)) / np.bincount(sw["combo"], None, len(combos))
            cands += [(float(mean[c]), tuple(combos[c].tolist())) for c in range(len(combos))]
            lx = np.nan_to_num(sw["land"][:, 0], nan=-np.inf)
            j = int(np.argmax(lx))
            if lx[j] > far[0]:
                far = (float(lx[j]), k, combos[sw["combo"][j]], prefix)
        cands.sort(key=lambda e: e[0])
        seen, order = set(), []
        for _, c in cands:
            if c not in seen:
                seen.add(c)
                order.append(np.array(c))
            if len(order) == top:
                break
        chosen.append(order)
    far_x, far_bin, far_params, far_file = far

    params, goals, starts, tag = [], [], [], []
    for k, order in enumerate(chosen):
        for c in order:
            params.append(np.repeat(c[None], PER_BIN, 0)); goals.append(np.tile(POINTS[k], (PER_BIN, 1)))
            starts.append(ev[k]); tag.append(("eval", k, c))
    params.append(np.repeat(far_params[None], PER_BIN, 0)); goals.append(np.tile(POINTS[far_bin], (PER_BIN, 1)))
    starts.append(ev[far_bin]); tag.append(("farthest", far_bin, far_params))
    t0 = time.time()
    r = run_episodes(weld, np.concatenate(params), np.concatenate(goals), np.concatenate(starts))
    res = {"weld": weld, "per_bin": [], "top": top}
    for i, (kind, k, c) in enumerate(tag):
        sl = slice(i * PER_BIN, (i + 1) * PER_BIN)
        entry = {"bin": k, "params": dict(zip(PARAMS, c.tolist())), **_summary(r, sl)}
        if kind == "farthest":
            res["farthest_sweep_landing"] = {"land_x_in_search": far_x, "found_in": far_file, **entry}
        else:
            res["per_bin"].append(entry)
    # per bin the best on the eval starts, then held out
    bests = []
    for k in range(len(POINTS)):
        cands = [e for e in res["per_bin"] if e["bin"] == k]
        bests.append(max(cands, key=lambda e: (e["success"], -e["final_dist_median"])))
    rh = run_episodes(weld, np.concatenate([np.repeat(np.array([b["params"][p] for p in PARAMS])[None], PER_BIN, 0)
                                            for b in bests]),
                      np.repeat(POINTS, PER_BIN, axis=0), held.reshape(-1, 3))
    res["best_per_bin"] = [{**b, "heldout": _summary(rh, slice(k * PER_BIN, (k + 1) * PER_BIN))}
                           for k, b in enumerate(bests)]
    res["wall_s"] = time.time() - t0
    (OUT / f"best_{weld}.json").write_text(json.dumps(res, indent=1) + "\n")
    print(f"best {weld}: {time.time() - t0:.0f} s")
    for b in res["best_per_bin"]:
        print(b["bin"], b["params"], "eval", b["success"], "heldout", b["heldout"]["success"], "land x",
              b["land_x_median"], b["land_x_min_max"])
    print("farthest", res["farthest_sweep_landing"]["land_x_in_search"], res["farthest_sweep_landing"]["params"],
          res["farthest_sweep_landing"]["land_x_min_max"], res["farthest_sweep_landing"]["success"])


def report() -> None:
    """throw_reach.json: per weld, the sweep's reach (landing points) and the per-bin best success."""
    out = {"scene": FETCH_PICK_AND_THROW.name, "steps": STEPS,
           "distance_threshold": FETCH_PICK_AND_THROW.distance_threshold,
           "bins": POINTS.tolist(), "grid": {k: list(v) for k, v in GRID.items()},
           "landing": f"first step with block x > {FIRST_WALL_X} and z <= {LAND_Z}",
           "x_at_clear": f"x where the falling block's centre comes down to z = {CLEAR_Z} (wall tops + half size)",
           "refine_grid": {k: list(v) for k, v in REFINE.items()},
           "bounce_grid": {k: list(v) for k, v in BOUNCE.items()}, "welds": {}}
    for weld in ("mujoco2", "mujoco3"):
        sweeps = load_sweep(weld)
        land = np.concatenate([sw["land"] for sw in sweeps])
        final = np.concatenate([sw["final"] for sw in sweeps])
        succ = np.concatenate([sw["success"] for sw in sweeps])
        rest2 = (final[:, 0] > FIRST_WALL_X) & (final[:, 2] <= LAND_Z)  # at rest on the bins' table at the end
        ok = np.isfinite(land[:, 0])
        b = json.loads((OUT / f"best_{weld}.json").read_text())
        clear = np.concatenate([sw["x_at_clear"] for sw in sweeps]) if "x_at_clear" in sweeps[0] else None
        bx = np.concatenate([sw["block_x_max"] for sw in sweeps]) if "block_x_max" in sweeps[0] else None
        refine = {}
        for prefix, k in itertools.product(("refine", "bounce"), range(len(POINTS))):
            f = OUT / f"{prefix}_{weld}_bin{k}.npz"
            if f.exists():
                d = np.load(f)
                ok_r = np.isfinite(d["land"][:, 0])
                j = int(np.nanargmax(np.nan_to_num(d["x_at_clear"], nan=-np.inf)))
                refine[f"{prefix}_bin{k}"] = {
                    "episodes": int(len(d["success"])), "successes": int(d["success"].sum()),
                    "farthest_landing_x": float(np.nanmax(d["land"][:, 0])) if ok_r.any() else None,
                    "landed_beyond_middle_wall_x_1.735": int((d["land"][ok_r, 0] > 1.735).sum()),
                    "block_x_max": float(d["block_x_max"].max()),
                    "x_at_clear_max": float(d["x_at_clear"][j]),
                    "x_at_clear_max_params": dict(zip(PARAMS, d["combos"][d["combo"][j]].tolist())),
                    "x_at_clear_max_release": {"pos": np.round(d["release_pos"][j], 3).tolist(),
                                               "vel": np.round(d["release_vel"][j], 3).tolist()}}
        # Free flight or skip? Compare x_at_clear with the ballistic carry from the release point and velocity,
        # over every search episode of this weld (sweep, refine, bounce).
        files = [OUT / f"{prefix}_{weld}_bin{k}.npz" for prefix in GRIDS for k in range(len(POINTS))]
        R = [np.load(f) for f in files if f.exists()]
        rp, rv = (np.concatenate([d[key] for d in R]) for key in ("release_pos", "release_vel"))
        xc, fin = (np.concatenate([d[key] for d in R]) for key in ("x_at_clear", "final"))
        vz, h = rv[:, 2], rp[:, 2] - CLEAR_Z
        ballistic = rp[:, 0] + rv[:, 0] * (vz + np.sqrt(vz * vz + 2 * 9.81 * np.maximum(h, 0))) / 9.81
        free = np.isfinite(xc) & (np.abs(xc - ballistic) < 0.03)
        skip = np.isfinite(xc) & (xc - ballistic > 0.05)
        far_final = fin[:, 0] > 1.735
        flight = {
            "episodes": int(len(xc)),
            "free_flight": "|x_at_clear - ballistic carry from the release state| < 3 cm",
            "free_flight_episodes": int(free.sum()),
            "free_flight_x_at_clear_max": float(xc[free].max()),
            "ballistic_carry_max": float(np.nanmax(ballistic)),
            "skip": "x_at_clear more than 5 cm beyond the ballistic carry (the block bounced off a wall top)",
            "skip_episodes": int(skip.sum()), "skip_x_at_clear_max": float(xc[skip].max()) if skip.any() else None,
            "ended_beyond_middle_wall": int(far_final.sum()),
            "ended_beyond_middle_wall_x_at_clear_median": float(np.nanmedian(xc[far_final])) if far_final.any()
            else None,
            "ended_beyond_middle_wall_by_skip": int((far_final & skip).sum()),
        }
        out["welds"][weld] = {
            "sweep_episodes": int(len(succ)), "sweep_success": float(succ.mean()),
            "all_searches_flight": flight,
            "x_at_clear_max": None if clear is None else float(np.nanmax(clear)),
            "x_at_clear_quantiles_50_90_99": None if clear is None else
            np.round(np.nanquantile(clear, [0.5, 0.9, 0.99]), 3).tolist(),
            "block_x_max": None if bx is None else float(bx.max()),
            "release_vx_max_m_s": float(np.nanmax(np.concatenate([sw["release_vel"][:, 0] for sw in sweeps]))),
            "release_vx_quantiles_50_90_m_s": np.round(np.nanquantile(
                np.concatenate([sw["release_vel"][:, 0] for sw in sweeps]), [0.5, 0.9]), 3).tolist(),
            "release_x_max_with_vx_over_0.5": float(np.nanmax(np.where(
                np.concatenate([sw["release_vel"][:, 0] for sw in sweeps]) > 0.5,
                np.concatenate([sw["release_pos"][:, 0] for sw in sweeps]), np.nan))),
            "refine_and_bounce": refine or None,
            "sweep_landed_beyond_first_wall": int(ok.sum()),
            "farthest_landing_x": float(np.nanmax(land[:, 0])),
            "landing_x_quantiles_50_90_99": np.round(np.quantile(land[ok, 0], [0.5, 0.9, 0.99]), 3).tolist(),
            "landed_beyond_middle_wall_x_1.735": int((land[ok, 0] > 1.735).sum()),
            "farthest_final_x_on_bin_table": float(final[rest2, 0].max()) if rest2.any() else None,
            "final_beyond_middle_wall": int((final[rest2, 0] > 1.735).sum()),
            "sweep_successes_per_bin": [int(sw["success"].sum()) for sw in sweeps],
            "farthest_params_on_20_starts": b["farthest_sweep_landing"],
            "best_per_bin": [{"bin": e["bin"], "goal": POINTS[e["bin"]].tolist(), "params": e["params"],
                              "success_eval_starts": e["success"], "success_heldout_starts": e["heldout"]["success"],
                              "land_x_median": e["land_x_median"], "land_x_min_max": e["land_x_min_max"],
                              "land_xy_std": e["land_xy_std"], "release_x_median": e["release_x_median"],
                              "release_z_median": e["release_z_median"], "release_vx_median": e["release_vx_median"],
                              "lifted": e["lifted"]} for e in b["best_per_bin"]],
        }
    (RESULTS / "throw_reach.json").write_text(json.dumps(out, indent=1) + "\n")
    print(json.dumps({w: {k: v for k, v in d.items() if k not in ("best_per_bin", "farthest_params_on_20_starts")}
                      for w, d in out["welds"].items()}, indent=1))
    for w, d in out["welds"].items():
        print(w, [(e["bin"], e["success_eval_starts"], e["success_heldout_starts"]) for e in d["best_per_bin"]])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("mode", choices=("sweep", "refine", "bounce", "best", "report", "probe"))
    parser.add_argument("--weld", choices=("mujoco2", "mujoco3"), default="mujoco2")
    parser.add_argument("--bins", type=int, nargs="+", default=list(range(8)))
    parser.add_argument("--starts", type=int, default=1)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--top", type=int, default=6)
    args = parser.parse_args()
    if args.mode == "sweep":
        sweep(args.weld, args.bins, args.starts, args.seed)
    elif args.mode in ("refine", "bounce"):
        sweep(args.weld, args.bins, args.starts, args.seed, prefix=args.mode)
    elif args.mode == "report":
        report()
    elif args.mode == "best":
        best(args.weld, args.top)
    elif args.mode == "probe":
        combos = grid_params()[:: max(1, len(grid_params()) // 64)][:64]
        goals = np.repeat(POINTS[[1, 5]], 32, axis=0)
        starts = FETCH_PICK_AND_THROW.sample_object_starts(np.random.default_rng(1), 64)
        t0 = time.time()
        r = run_episodes(args.weld, combos, goals, starts)
        print(f"64 episodes in {time.time() - t0:.1f} s")
        for k in range(0, 64, 4):
            print(combos[k], r["release_step"][k], np.round(r["release_pos"][k], 3), np.round(r["release_vel"][k], 2),
                  np.round(r["land"][k], 3), np.round(r["final"][k], 3), r["success"][k], round(r["grip_x_max"][k], 3))


if __name__ == "__main__":
    main()
