"""Throughput of `ghgg.envs.sim.FetchBatch` against the bare physics limit, measured in one run. Prints one JSON object.

    .venv/bin/python benchmarks/sim_throughput.py [--scene FetchPushLabyrinth] [--num-envs 50] [--nthread 2]

Measured (env steps per second; one env step = scene.n_substeps = 20 physics substeps):

- ``batched_steps_per_s``: FetchBatch.step with uniform random actions over episodes of `--episode-steps` steps,
  ``reset`` at the start of each episode included; observations, rewards and success computed.
- ``physics_limit_steps_per_s``: bare ``mujoco.rollout.Rollout(nthread)`` replaying the very same physics (the
  recorded start state, warmstart and per-step mocap/ctrl controls of every env step of the batched run), 20
  substeps per call, no observation work.
- ``engine_only_steps_per_s``: the same replay through ``mujoco.batch.Batch`` (FetchBatch's engine) without the
  Python around it, to split FetchBatch's overhead into engine and Python parts.
- ``ratio_to_limit`` = batched / physics limit.
- ``gym_env_steps_per_s``: one `FetchGoalEnv` (a batch of one on one thread), for comparison with
  Gymnasium-Robotics' ~1,300 steps/s single env.

The three are timed step by step in turn (`--rounds` passes over `--episodes` episodes) so that load from other
processes falls on them alike; the headline rates sum each step's fastest round (as timeit takes the minimum:
other processes on the cores only ever slow a step down), ``all_rounds`` gives the plain totals.
``load_avg`` is os.getloadavg() at the start and end; other processes sharing the cores lower every number.
"""

from __future__ import annotations

import argparse
import json
import os
import time

import mujoco
import numpy as np
from mujoco import rollout
from mujoco.batch import Batch

from ghgg.envs.sim import FetchBatch, FetchGoalEnv

INTEGRATION = int(mujoco.mjtState.mjSTATE_INTEGRATION)
FULLPHYSICS = int(mujoco.mjtState.mjSTATE_FULLPHYSICS)
CONTROL = int(mujoco.mjtState.mjSTATE_CTRL | mujoco.mjtState.mjSTATE_MOCAP_POS | mujoco.mjtState.mjSTATE_MOCAP_QUAT)


def run_batched(batch: FetchBatch, actions: np.ndarray, seed: int, record: bool = False):
    """One episode of actions [T, N, 4] after a reset; returns seconds, or the recorded rows before and after
    every step, [T, N, nstate] each."""
    before, after = [], []
    start = time.perf_counter()
    batch.reset(seed=seed)
    for action in actions:
        if record:
            before.append(batch.get_states())
        batch.step(action)
        if record:
            after.append(batch.get_states())
    elapsed = time.perf_counter() - start
    return (np.stack(before), np.stack(after)) if record else elapsed


def replay_inputs(model: mujoco.MjModel, before: np.ndarray, after: np.ndarray, n_substeps: int):
    """Replay inputs per env step: FULLPHYSICS start states [S, N, nfull], warmstarts [S, N, nv] and controls
    [S, N, n_substeps, ncontrol] for rollout, and INTEGRATION rows [S, N, nstate] (start state with that step's
    controls) for mujoco.batch. The controls a step wrote are in the rows after it."""
    data = mujoco.MjData(model)
    steps, n = before.shape[:2]
    full = np.empty((steps, n, mujoco.mj_stateSize(model, FULLPHYSICS)))
    warm = np.empty((steps, n, model.nv))
    control = np.empty((steps, n, mujoco.mj_stateSize(model, CONTROL)))
    rows = np.empty_like(before)
    for s in range(steps):
        for i in range(n):
            mujoco.mj_setState(model, data, after[s, i], INTEGRATION)
            mujoco.mj_getState(model, data, control[s, i], CONTROL)
            mujoco.mj_setState(model, data, before[s, i], INTEGRATION)
            mujoco.mj_getState(model, data, full[s, i], FULLPHYSICS)
            warm[s, i] = data.qacc_warmstart
            mujoco.mj_setState(model, data, control[s, i], CONTROL)
            mujoco.mj_getState(model, data, rows[s, i], INTEGRATION)
    control = np.ascontiguousarray(np.repeat(control[:, :, None], n_substeps, axis=2))
    return full, warm, control, rows


class Replays:
    """The bare engines replaying recorded env steps: `rollout(e, k)` / `engine(e, k)` run episode e's step k for
    all N envs (20 substeps) and return the seconds taken."""

    def __init__(self, model: mujoco.MjModel, nthread: int, replays: list, n_substeps: int):
        n = replays[0][0].shape[1]
        self.replays, self.n_substeps = replays, n_substeps
        self.models = [model] * n
        self.datas = [mujoco.MjData(model) for _ in range(nthread)]
        self.state = np.empty((n, n_substeps, replays[0][0].shape[2]))
        self.sensordata = np.empty((n, n_substeps, model.nsensordata))
        self.pool = rollout.Rollout(nthread=nthread)
        self.batch = Batch(model, n, nthread=nthread, persistent=True)
        self.batch.bind("sensordata")

    def rollout(self, e: int, k: int) -> float:
        full, warm, control, _ = self.replays[e]
        start = time.perf_counter()
        self.pool.rollout(self.models, self.datas, full[k], control[k], control_spec=CONTROL, skip_checks=True,
                          nstep=self.n_substeps, initial_warmstart=warm[k], state=self.state,
                          sensordata=self.sensordata)
        return time.perf_counter() - start

    def engine(self, e: int, k: int) -> float:
        rows = self.replays[e][3]
        start = time.perf_counter()
        self.batch.state[:] = rows[k]
        self.batch.step(nstep=self.n_substeps, stage=int(mujoco.mjtStage.mjSTAGE_VEL))
        return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="FetchPushLabyrinth")
    parser.add_argument("--num-envs", type=int, default=50)
    parser.add_argument("--nthread", type=int, default=2)
    parser.add_argument("--episodes", type=int, default=3)
    parser.add_argument("--episode-steps", type=int, default=100)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    load_start = os.getloadavg()

    batch = FetchBatch(args.scene, args.num_envs, nthread=args.nthread)
    n_substeps = batch.scene.n_substeps
    rng = np.random.default_rng(args.seed)
    actions = rng.uniform(-1.0, 1.0, size=(args.episodes, args.episode_steps, args.num_envs, 4))
    steps = args.episodes * args.episode_steps * args.num_envs

    run_batched(batch, actions[0, :20], args.seed)  # warm-up
    replays = []
    for e in range(args.episodes):
        before, after = run_batched(batch, actions[e], args.seed + e, record=True)
        replays.append(replay_inputs(batch.model, before, after, n_substeps))

    # Interleaved step by step, so that load from other processes falls on the three measurements alike;
    # times[method][round, episode, step]; a batched episode's reset is counted in its first step.
    bare = Replays(batch.model, args.nthread, replays, n_substeps)
    shape = (args.rounds, args.episodes, args.episode_steps)
    times = {key: np.zeros(shape) for key in ("batched", "limit", "engine")}
    for r in range(args.rounds):
        for e in range(args.episodes):
            start = time.perf_counter()
            batch.reset(seed=args.seed + e)
            times["batched"][r, e, 0] = time.perf_counter() - start
            for k in range(args.episode_steps):
                start = time.perf_counter()
                batch.step(actions[e, k])
                times["batched"][r, e, k] += time.perf_counter() - start
                times["limit"][r, e, k] = bare.rollout(e, k)
                times["engine"][r, e, k] = bare.engine(e, k)
    best = {key: steps / value.min(axis=0).sum() for key, value in times.items()}  # fastest round of each step
    mean = {key: steps * args.rounds / value.sum() for key, value in times.items()}  # every round

    env = FetchGoalEnv(args.scene)
    env.reset(seed=args.seed)
    env_actions = rng.uniform(-1.0, 1.0, size=(500, 4))
    start = time.perf_counter()
    for k, a in enumerate(env_actions):
        if k % args.episode_steps == 0:
            env.reset()
        env.step(a)
    gym_rate = len(env_actions) / (time.perf_counter() - start)

    print(json.dumps({
        "scene": args.scene,
        "num_envs": args.num_envs,
        "nthread": args.nthread,
        "env_steps_per_round": steps,
        "rounds": args.rounds,
        "batched_steps_per_s": round(best["batched"], 1),
        "physics_limit_steps_per_s": round(best["limit"], 1),
        "ratio_to_limit": round(best["batched"] / best["limit"], 3),
        "engine_only_steps_per_s": round(best["engine"], 1),
        "all_rounds": {key: round(value, 1) for key, value in mean.items()},
        "gym_env_steps_per_s": round(gym_rate, 1),
        "batched_ms_per_step_call": round(1e3 * args.num_envs / best["batched"], 3),
        "cpu_count": os.cpu_count(),
        "load_avg": [round(x, 2) for x in load_start + os.getloadavg()],
        "mujoco": mujoco.__version__,
    }))


if __name__ == "__main__":
    main()
