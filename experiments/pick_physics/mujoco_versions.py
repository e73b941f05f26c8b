"""Do MuJoCo 2.3.7 and 4.1.0 move the block the same way on our FetchPickNoObstacle model? (mujoco_versions.md)

Self-contained (plain mujoco + numpy, no ghgg), so that one file runs in both venvs. It re-implements ghgg's env
step (ghgg.envs.sim.batch.FetchBatch.step), exactly:

  a = clip(action, -1, 1)
  mocap_pos  = gripper_link body position (sensor) + 0.05 * a[:3]
  mocap_quat = normalise(gripper_link body quaternion (sensor) + [1, 0, 1, 0])
  ctrl       = finger joint qpos (of each actuator's joint) + a[3]      (free gripper)
  20 x mj_step (2 ms), then the positions / velocities / sensors are recomputed at the new state (mj_forward).

Reset states (qpos, qvel, ctrl, act, mocap pose, warmstart, ...) come from ghgg's FetchBatch.reset(seed=[0..N-1])
under mujoco 4.1, saved by mujoco_versions_setup.py export together with the XML. Both files live in
results/pick_physics/mujoco_versions/ (or $MUJOCO_VERSIONS_DATA, the folder every mode reads and writes).

Modes:
  actions   generate mujoco_versions/actions.npz once (any version; we ran it under 4.1): 200 noisy scripted-grasp
            episodes and 200 uniform-random episodes, 100 steps each (see make_actions).
  run       run every experiment under the installed mujoco; writes mujoco_versions/stats_<tag>.json and
            traj_<tag>.npz (tag = mujoco version, or --tag).
  compare   side-by-side comparison of two runs; writes mujoco_versions.json and prints a table.

    .venv/bin/python       experiments/pick_physics/mujoco_versions.py actions
    .venv/bin/python       experiments/pick_physics/mujoco_versions.py run
    /tmp/mj237/bin/python  experiments/pick_physics/mujoco_versions.py run
    .venv/bin/python       experiments/pick_physics/mujoco_versions.py run --tag 4.1.0_perturbed_1e-4 --perturb 1e-4
    .venv/bin/python       experiments/pick_physics/mujoco_versions.py compare 4.1.0 2.3.7 \
                               --reference 4.1.0_perturbed_1e-9 4.1.0_perturbed_1e-4
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import mujoco
import numpy as np

RESULTS = Path(__file__).resolve().parents[2] / "results" / "pick_physics"  # where this study's outputs live
DATA = Path(os.environ.get("MUJOCO_VERSIONS_DATA", RESULTS / "mujoco_versions"))
XML = DATA / "FetchPickNoObstacle.xml"

N_SUBSTEPS = 20
ACTION_SCALE = 0.05
GRIPPER_ROTATION = np.array([1.0, 0.0, 1.0, 0.0])
STEPS = 100
RAISED = 0.025  # m above the start height: "raised"
HELD_DISTANCE = 0.03  # grip site within this of a raised block: "held"
LIFT_SUCCESS = 0.15  # closed-loop pick: block 15 cm up ...
HOLD_STEPS = 20  # ... for 20 consecutive steps
GAIN = 20.0  # scripted controllers: action per metre of error (as ghgg.envs.scripted)
OPEN, CLOSED = 1.0, -1.0


STATE_FIELDS = ("qpos", "qvel", "ctrl", "act", "mocap_pos", "mocap_quat", "qacc_warmstart", "qfrc_applied",
                "xfrc_applied")


def use_weld(m: mujoco.MjModel, weld: str) -> None:
    """As ghgg's GripperWeld.MUJOCO2 for weld "mujoco2": the translational weight on all six weld rows."""
    if weld == "mujoco2":
        for i in range(m.neq):
            if m.eq_type[i] == mujoco.mjtEq.mjEQ_WELD:
                for body in (m.eq_obj1id[i], m.eq_obj2id[i]):
                    m.body_invweight0[body, 1] = m.body_invweight0[body, 0]


def sensor_range(m: mujoco.MjModel, name: str, count: int = 1) -> range:
    """The sensordata entries of ghgg's sensors ghgg:<name>:0 .. :<count - 1>."""
    first = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, f"ghgg:{name}:0")
    last = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, f"ghgg:{name}:{count - 1}")
    return range(int(m.sensor_adr[first]), int(m.sensor_adr[last] + m.sensor_dim[last]))


def restore(m: mujoco.MjModel, d: mujoco.MjData, resets: dict, i: int, object_qadr: int, perturb: float) -> None:
    """Reset state i of resets.npz, the block start moved by `perturb` metres in x (the chaos reference)."""
    mujoco.mj_resetData(m, d)
    d.time = float(resets["time"][i])
    for field in STATE_FIELDS:
        getattr(d, field)[:] = resets[field][i]
    d.qpos[object_qadr] += perturb
    mujoco.mj_forward(m, d)


def env_step(m: mujoco.MjModel, d: mujoco.MjData, action: np.ndarray, link_pos: slice, link_quat: slice,
             act_qadr: np.ndarray) -> None:
    """ghgg.envs.sim.batch.FetchBatch.step for one env: mocap = gripper_link pose + 0.05 a[:3],
    fingers = qpos + a[3]."""
    sd = d.sensordata
    a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
    d.mocap_pos[0] = sd[link_pos] + a[:3] * ACTION_SCALE
    quat = (sd[link_quat] + GRIPPER_ROTATION)[None]  # (1, 4), normalised as FetchBatch does
    quat /= np.sqrt(np.einsum("ij,ij->i", quat, quat))[:, None]
    d.mocap_quat[0] = quat[0]
    d.ctrl[:] = d.qpos[act_qadr] + a[3]
    mujoco.mj_step(m, d, nstep=N_SUBSTEPS)
    mujoco.mj_forward(m, d)


class Env:
    """One Fetch env on the exported model, stepped as ghgg's FetchBatch steps it."""

    def __init__(self, xml: Path = XML, weld: str = "native"):
        self.m = mujoco.MjModel.from_xml_path(str(xml))
        m = self.m
        use_weld(m, weld)
        self.d = mujoco.MjData(m)

        def sensor(name: str, count: int = 1) -> slice:
            entries = sensor_range(m, name, count)
            return slice(entries.start, entries.stop)

        self.s_grip = sensor("grip_pos")
        self.s_block = sensor("object_pos")
        self.s_link_pos = sensor("gripper_link_pos")
        self.s_link_quat = sensor("gripper_link_quat")
        self.s_fingers = sensor("finger_qpos", 2)
        self.act_qadr = np.array([m.jnt_qposadr[m.actuator_trnid[i, 0]] for i in range(m.nu)])
        obj = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "object0:joint")
        self.obj_qadr = int(m.jnt_qposadr[obj])

    def reset(self, resets: dict, i: int, perturb: float = 0.0) -> None:
        restore(self.m, self.d, resets, i, self.obj_qadr, perturb)

    def step(self, action: np.ndarray) -> None:
        env_step(self.m, self.d, action, self.s_link_pos, self.s_link_quat, self.act_qadr)

    def grip(self) -> np.ndarray:
        return self.d.sensordata[self.s_grip].copy()

    def block(self) -> np.ndarray:
        return self.d.sensordata[self.s_block].copy()

    def fingers(self) -> np.ndarray:
        return self.d.sensordata[self.s_fingers].copy()

    def warnings(self) -> int:
        return int(sum(int(w.number) for w in self.d.warning))


def load_resets() -> dict:
    with np.load(DATA / "resets.npz") as f:
        return {k: f[k] for k in f.files}


# --------------------------------------------------------------------------------------------- action sets

def make_actions(n: int = 200, seed: int = 0) -> None:
    """Open-loop action sets, identical for both versions.

    scripted: a noisy pick (raise with closed fingers, over the block with open fingers, descend, wait, close,
    lift 20 cm), generated in closed loop on the *contact-free* model (contacts disabled: the gripper then moves in
    free space, where the versions agree, and the plan aims at the block's start, not at where the contact physics
    of either version put it). Per episode: grasp offset xy ~ N(0, 8 mm), z ~ U(-5, +15) mm, height above the
    block U(5, 10) cm, arrival tolerance U(5, 15) mm, 0-3 wait steps, 0-8 close steps, lift speed U(0.4, 1.0) of a
    full action, and Gaussian noise of std U(0.2, 0.3) on all four action entries at every step.
    random: uniform actions in [-1, 1]^4.
    Reset k of resets.npz starts episode k of both sets.
    """
    resets = load_resets()
    env = Env()
    env.m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    rng = np.random.default_rng(seed)
    scripted = np.empty((n, STEPS, 4))
    params = []
    for e in range(n):
        r = np.random.default_rng([seed, e])
        p = dict(off_xy=r.normal(0.0, 0.008, 2), off_z=r.uniform(-0.005, 0.015), above=r.uniform(0.05, 0.10),
                 tol=r.uniform(0.005, 0.015), wait=int(r.integers(0, 4)), close=int(r.integers(0, 9)),
                 lift_speed=r.uniform(0.4, 1.0), noise=r.uniform(0.2, 0.3))
        env.reset(resets, e)
        b0 = resets["qpos"][e, env.obj_qadr:env.obj_qadr + 3]
        grasp = b0 + np.array([*p["off_xy"], p["off_z"]])
        phase, timer = "raise", 0
        for t in range(STEPS):
            g = env.grip()
            if phase == "raise" and abs(b0[2] + p["above"] - g[2]) < p["tol"]:
                phase = "above"
            if phase == "above" and np.linalg.norm(grasp[:2] - g[:2]) < p["tol"]:
                phase = "descend"
            if phase == "descend" and np.linalg.norm(grasp - g) < p["tol"]:
                phase, timer = "wait", 0
            if phase == "wait" and timer >= p["wait"]:
                phase, timer = "close", 0
            if phase == "close" and timer >= p["close"]:
                phase = "lift"
            if phase == "raise":
                target, fingers = np.array([g[0], g[1], b0[2] + p["above"]]), CLOSED
            elif phase == "above":
                target, fingers = np.array([grasp[0], grasp[1], b0[2] + p["above"]]), OPEN
            elif phase in ("descend", "wait"):
                target, fingers = grasp, OPEN
            elif phase == "close":
                target, fingers = grasp, CLOSED
            else:
                target, fingers = np.array([grasp[0], grasp[1], b0[2] + 0.20]), CLOSED
            move = np.clip((target - g) * GAIN, -1.0, 1.0)
            if phase == "lift":
                move *= p["lift_speed"]
            a = np.clip(np.append(move, fingers) + r.normal(0.0, p["noise"], 4), -1.0, 1.0)
            scripted[e, t] = a
            env.step(a)
            timer += 1
        params.append({k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in p.items()})
    random = rng.uniform(-1.0, 1.0, (n, STEPS, 4))
    np.savez_compressed(DATA / "actions.npz", scripted_actions=scripted, scripted_reset=np.arange(n),
                        random_actions=random, random_reset=np.arange(n),
                        scripted_params=json.dumps(params), generated_with=mujoco.__version__)
    print(f"wrote {DATA / 'actions.npz'}: scripted {scripted.shape}, random {random.shape} "
          f"(generated under mujoco {mujoco.__version__})")


# --------------------------------------------------------------------------------------------- experiments

def open_loop(env: Env, resets: dict, actions: np.ndarray, reset_ids: np.ndarray, perturb: float,
              contact: bool = True) -> dict:
    """Replay actions (E, T, 4); returns trajectories (E, T+1, ...) and per-episode outcomes."""
    flags = env.m.opt.disableflags
    if not contact:
        env.m.opt.disableflags = flags | int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    n, steps = actions.shape[:2]
    grip = np.empty((n, steps + 1, 3))
    block = np.empty((n, steps + 1, 3))
    fingers = np.empty((n, steps + 1, 2))
    warn = np.zeros(n, dtype=np.int64)
    try:
        for e in range(n):
            env.reset(resets, int(reset_ids[e]), perturb)
            grip[e, 0], block[e, 0], fingers[e, 0] = env.grip(), env.block(), env.fingers()
            for t in range(steps):
                env.step(actions[e, t])
                grip[e, t + 1], block[e, t + 1], fingers[e, t + 1] = env.grip(), env.block(), env.fingers()
            warn[e] = env.warnings()
    finally:
        env.m.opt.disableflags = flags
    return {"grip": grip, "block": block, "fingers": fingers, "warnings": warn}


def outcomes(tr: dict, rest_z: np.ndarray) -> dict:
    lift = tr["block"][:, :, 2] - rest_z[:, None]  # (E, T+1)
    near = np.linalg.norm(tr["grip"] - tr["block"], axis=2) < HELD_DISTANCE
    held = (lift > RAISED) & near
    return {"max_lift": lift.max(axis=1), "raised": lift.max(axis=1) > RAISED, "held": held.any(axis=1),
            "held_steps": held.sum(axis=1), "held_at_end": held[:, -1], "final_lift": lift[:, -1],
            "final_block": tr["block"][:, -1], "final_fingers": tr["fingers"][:, -1],
            "xy_moved": np.linalg.norm(tr["block"][:, -1, :2] - tr["block"][:, 0, :2], axis=1)}


def closed_loop_pick(env: Env, resets: dict, n: int, perturb: float) -> dict:
    """ghgg.envs.scripted.PickAndPlace's pick, re-implemented: raise (closed), over the block (open), descend to the
    block centre, close for 6 steps, lift to 20 cm above the start height; success: block >= 15 cm up for 20
    consecutive steps within 100 steps."""
    grip = np.empty((n, STEPS + 1, 3))
    block = np.empty((n, STEPS + 1, 3))
    fingers = np.empty((n, STEPS + 1, 2))
    success = np.zeros(n, dtype=bool)
    success_step = np.full(n, -1)
    phases = []
    tilt = np.zeros((n, STEPS + 1))
    link = mujoco.mj_name2id(env.m, mujoco.mjtObj.mjOBJ_BODY, "robot0:gripper_link")
    for e in range(n):
        env.reset(resets, e, perturb)
        rest_z = env.block()[2]
        quat0 = env.d.xquat[link].copy()
        phase, timer, run, log = 0, 0, 0, []
        grip[e, 0], block[e, 0], fingers[e, 0] = env.grip(), env.block(), env.fingers()
        for t in range(STEPS):
            g, b = env.grip(), env.block()
            target, f = g.copy(), OPEN
            if phase == 0:  # raise, closed (the fingers start at the block)
                target[2], f = b[2] + 0.08, CLOSED
            elif phase == 1:  # over the block, open
                target[:2], target[2] = b[:2], b[2] + 0.08
            elif phase == 2:  # down to the block centre
                target = b.copy()
            elif phase == 3:  # close
                target, f = b.copy(), CLOSED
            else:  # lift
                target[2], f = rest_z + 0.20, CLOSED
            err = target - g
            near_xy, near_z = np.linalg.norm(err[:2]) < 0.01, abs(err[2]) < 0.01
            if phase == 3:
                timer += 1
            advance = ((phase == 0 and near_z) or (phase == 1 and near_xy) or (phase == 2 and near_xy and near_z)
                       or (phase == 3 and timer >= 6))
            action = np.append(np.clip(err * GAIN, -1.0, 1.0), f)
            if advance:
                phase = min(phase + 1, 4)
            log.append(phase)
            env.step(action)
            grip[e, t + 1], block[e, t + 1], fingers[e, t + 1] = env.grip(), env.block(), env.fingers()
            tilt[e, t + 1] = 2 * np.degrees(np.arccos(min(1.0, abs(float(env.d.xquat[link] @ quat0)))))
            run = run + 1 if block[e, t + 1, 2] - rest_z >= LIFT_SUCCESS else 0
            if run >= HOLD_STEPS and not success[e]:
                success[e], success_step[e] = True, t + 1
        phases.append(log)
    return {"grip": grip, "block": block, "fingers": fingers, "success": success, "success_step": success_step,
            "phases": np.array(phases), "tilt": tilt}


def weld_probe(env: Env, resets: dict) -> dict:
    """The mocap weld alone (contacts off, reset 0): grip displacement per env step and gripper_link tilt from
    its start orientation under constant actions, and the weld rows' constraint regulariser (efc_D) at the start."""
    m, d = env.m, env.d
    link = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "robot0:gripper_link")
    flags = m.opt.disableflags
    m.opt.disableflags = flags | int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    out = {}
    try:
        for name, a in (("+x", (1, 0, 0, 0)), ("-x", (-1, 0, 0, 0)), ("+y", (0, 1, 0, 0)), ("+z", (0, 0, 1, 0)),
                        ("0.5x", (0.5, 0, 0, 0)), ("zero", (0, 0, 0, 0))):
            env.reset(resets, 0)
            quat0, grips, tilts = d.xquat[link].copy(), [env.grip()], []
            for _ in range(8):
                env.step(np.array(a, dtype=np.float64))
                grips.append(env.grip())
                tilts.append(2 * np.degrees(np.arccos(min(1.0, abs(float(d.xquat[link] @ quat0))))))
            displacement = np.linalg.norm(np.diff(grips, axis=0), axis=1) * 1e3
            out[name] = {"step_displacement_mm": displacement.round(3).tolist(),
                         "tilt_deg": np.round(tilts, 3).tolist()}
        env.reset(resets, 0)
        rows = np.flatnonzero(d.efc_type[:d.nefc] == int(mujoco.mjtConstraint.mjCNSTR_EQUALITY))
        out["weld_efc_D_at_reset"] = d.efc_D[rows].tolist()
        out["gripper_link_invweight0"] = m.body_invweight0[link].tolist()
    finally:
        m.opt.disableflags = flags
    return out


def model_info(m: mujoco.MjModel) -> dict:
    def geom(name):
        i = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name)
        return {"friction": m.geom_friction[i].tolist(), "solref": m.geom_solref[i].tolist(),
                "solimp": m.geom_solimp[i].tolist(), "condim": int(m.geom_condim[i]),
                "margin": float(m.geom_margin[i]), "size": m.geom_size[i].tolist(),
                "priority": int(m.geom_priority[i])}

    def joint(name):
        i = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
        return {"damping": float(m.dof_damping[m.jnt_dofadr[i]]), "armature": float(m.dof_armature[m.jnt_dofadr[i]]),
                "range": m.jnt_range[i].tolist(), "solref_limit": m.jnt_solref[i].tolist(),
                "solimp_limit": m.jnt_solimp[i].tolist()}

    opt = m.opt
    return {
        "nbody": m.nbody, "ngeom": m.ngeom, "njnt": m.njnt, "nq": m.nq, "nv": m.nv, "nu": m.nu, "neq": m.neq,
        "nmesh": m.nmesh, "nsensor": m.nsensor,
        "opt": {"timestep": opt.timestep, "solver": int(opt.solver), "iterations": int(opt.iterations),
                "tolerance": opt.tolerance, "cone": int(opt.cone), "impratio": opt.impratio,
                "integrator": int(opt.integrator), "jacobian": int(opt.jacobian), "gravity": opt.gravity.tolist(),
                "disableflags": int(opt.disableflags), "enableflags": int(opt.enableflags),
                "noslip_iterations": int(opt.noslip_iterations)},
        "geoms": {g: geom(g) for g in ("robot0:r_gripper_finger_link", "robot0:l_gripper_finger_link", "object0",
                                       "table0")},
        "finger_joints": {j: joint(j) for j in ("robot0:r_gripper_finger_joint", "robot0:l_gripper_finger_joint")},
        "object_joint_damping": float(m.dof_damping[m.jnt_dofadr[mujoco.mj_name2id(
            m, mujoco.mjtObj.mjOBJ_JOINT, "object0:joint")]]),
        "actuator_gainprm": m.actuator_gainprm[:, :3].tolist(), "actuator_biasprm": m.actuator_biasprm[:, :3].tolist(),
        "actuator_ctrlrange": m.actuator_ctrlrange.tolist(),
        "body_mass": {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, i): float(m.body_mass[i]) for i in range(m.nbody)},
        "weld_eq_data": m.eq_data[0, :11].tolist(), "weld_solref": m.eq_solref[0].tolist(),
        "weld_solimp": m.eq_solimp[0].tolist(),
    }


def summarise_open(o: dict, warn: np.ndarray) -> dict:
    n = len(o["max_lift"])
    q = lambda x: [float(v) for v in np.percentile(x, [10, 25, 50, 75, 90])]  # noqa: E731
    return {"episodes": n,
            "raised": int(o["raised"].sum()), "held": int(o["held"].sum()), "held_at_end": int(o["held_at_end"].sum()),
            "lifted_10cm": int((o["max_lift"] > 0.10).sum()),
            "max_lift_median": float(np.median(o["max_lift"])), "max_lift_mean": float(np.mean(o["max_lift"])),
            "max_lift_p10_25_50_75_90": q(o["max_lift"]),
            "max_lift_median_of_raised": float(np.median(o["max_lift"][o["raised"]])) if o["raised"].any() else None,
            "held_steps_mean": float(o["held_steps"].mean()),
            "final_lift_median": float(np.median(o["final_lift"])),
            "xy_moved_median": float(np.median(o["xy_moved"])),
            "final_finger_gap_median": float(np.median(o["final_fingers"].sum(axis=1))),
            "episodes_with_mujoco_warnings": int((warn > 0).sum())}


def run(tag: str | None, perturb: float, closed_n: int, free_n: int, weld: str = "native") -> None:
    tag = tag or mujoco.__version__
    env, resets = Env(weld=weld), load_resets()
    with np.load(DATA / "actions.npz") as f:
        acts = {k: f[k] for k in f.files}
    stats = {"tag": tag, "mujoco": mujoco.__version__, "python": platform.python_version(),
             "numpy": np.__version__, "perturb_block_x_m": perturb, "weld": weld, "model": model_info(env.m),
             "experiments": {}}
    traj = {}
    for name in ("scripted", "random"):
        start = time.process_time()
        tr = open_loop(env, resets, acts[f"{name}_actions"], acts[f"{name}_reset"], perturb)
        rest_z = resets["qpos"][acts[f"{name}_reset"], env.obj_qadr + 2]
        o = outcomes(tr, rest_z)
        stats["experiments"][name] = summarise_open(o, tr["warnings"]) | {"cpu_s": time.process_time() - start}
        for k in ("grip", "block", "fingers"):
            traj[f"{name}_{k}"] = tr[k]
        for k in ("max_lift", "raised", "held", "held_at_end"):
            traj[f"{name}_{k}"] = o[k]
        print(name, stats["experiments"][name], flush=True)
    start = time.process_time()
    free = open_loop(env, resets, acts["scripted_actions"][:free_n], acts["scripted_reset"][:free_n], 0.0,
                     contact=False)
    traj["free_grip"], traj["free_fingers"] = free["grip"], free["fingers"]
    stats["experiments"]["free_space"] = {"episodes": free_n, "note": "scripted actions, contacts disabled",
                                          "cpu_s": time.process_time() - start}
    start = time.process_time()
    cl = closed_loop_pick(env, resets, closed_n, perturb)
    rest = cl["block"][:, 0, 2]
    lift = cl["block"][:, :, 2] - rest[:, None]
    stats["experiments"]["closed_loop_pick"] = {
        "episodes": closed_n, "success": int(cl["success"].sum()),
        "success_seeds": np.flatnonzero(cl["success"]).tolist(),
        "success_step_median": float(np.median(cl["success_step"][cl["success"]])) if cl["success"].any() else None,
        "max_lift_median": float(np.median(lift.max(axis=1))), "max_lift": lift.max(axis=1).round(4).tolist(),
        "final_lift": lift[:, -1].round(4).tolist(),
        # the held block slipping down the fingers (grip - block height, growth from step 60 to 100) and the
        # gripper's tilt from its start orientation while lifting / holding (steps 40-100)
        "slip_steps_60_100_mm_median": float(np.median(((cl["grip"][:, -1, 2] - cl["block"][:, -1, 2])
                                                        - (cl["grip"][:, 60, 2] - cl["block"][:, 60, 2])) * 1e3)),
        "grip_minus_block_z_at_end_mm_median": float(np.median((cl["grip"][:, -1, 2] - cl["block"][:, -1, 2]) * 1e3)),
        "tilt_deg_max": float(cl["tilt"].max()), "tilt_deg_median_steps_40_100": float(np.median(cl["tilt"][:, 40:])),
        "cpu_s": time.process_time() - start}
    print("closed_loop_pick", stats["experiments"]["closed_loop_pick"], flush=True)
    stats["experiments"]["weld_probe"] = weld_probe(env, resets)
    print("weld_probe", stats["experiments"]["weld_probe"], flush=True)
    for k in ("grip", "block", "fingers", "success", "phases", "tilt"):
        traj[f"closed_{k}"] = cl[k]
    (DATA / f"stats_{tag}.json").write_text(json.dumps(stats, indent=2) + "\n")
    np.savez_compressed(DATA / f"traj_{tag}.npz", **traj)
    print(f"wrote {DATA / f'stats_{tag}.json'} and traj_{tag}.npz")


# --------------------------------------------------------------------------------------------- comparison

def _first_exceed(diff: np.ndarray, threshold: float) -> np.ndarray:
    """(E, T) -> first step index where diff > threshold, or -1."""
    over = diff > threshold
    return np.where(over.any(axis=1), over.argmax(axis=1), -1)


def _paired(ta, tb, a: str, b: str) -> dict:
    """Episode-by-episode comparison of two runs' trajectories (same actions, same resets)."""
    paired = {}
    for name in ("scripted", "random"):
        bd = np.linalg.norm(ta[f"{name}_block"] - tb[f"{name}_block"], axis=2)  # (E, T+1)
        gd = np.linalg.norm(ta[f"{name}_grip"] - tb[f"{name}_grip"], axis=2)
        ra, rb = ta[f"{name}_raised"], tb[f"{name}_raised"]
        ha, hb = ta[f"{name}_held"], tb[f"{name}_held"]
        first_mm = _first_exceed(bd, 1e-3)
        # the grip while the block has not moved (by 1 um) in either run: free-space motion
        moved = (np.linalg.norm(ta[f"{name}_block"] - ta[f"{name}_block"][:, :1], axis=2) > 1e-6) | \
                (np.linalg.norm(tb[f"{name}_block"] - tb[f"{name}_block"][:, :1], axis=2) > 1e-6)
        untouched = np.cumsum(moved, axis=1) == 0
        paired[name] = {
            "raised_both": int((ra & rb).sum()), f"raised_only_{a}": int((ra & ~rb).sum()),
            f"raised_only_{b}": int((~ra & rb).sum()), "raised_neither": int((~ra & ~rb).sum()),
            "held_both": int((ha & hb).sum()), f"held_only_{a}": int((ha & ~hb).sum()),
            f"held_only_{b}": int((~ha & hb).sum()),
            "max_lift_abs_diff_median": float(np.median(np.abs(ta[f"{name}_max_lift"] - tb[f"{name}_max_lift"]))),
            f"max_lift_diff_mean_{a}_minus_{b}": float(np.mean(ta[f"{name}_max_lift"] - tb[f"{name}_max_lift"])),
            "final_block_diff_median": float(np.median(bd[:, -1])),
            "final_block_diff_over_1cm": int((bd[:, -1] > 0.01).sum()),
            "episodes_block_diverged_1mm": int((first_mm >= 0).sum()),
            "first_step_block_diverged_1mm_median": float(np.median(first_mm[first_mm >= 0]))
            if (first_mm >= 0).any() else None,
            "block_diff_at_step0_max": float(bd[:, 0].max()),
            "grip_diff_max_before_block_moves": float(gd[untouched].max()) if untouched.any() else None,
            "steps_before_block_moves_median": float(np.median(untouched.sum(axis=1))),
        }
    paired["free_space"] = {
        "episodes": int(ta["free_grip"].shape[0]),
        "grip_diff_max": float(np.abs(ta["free_grip"] - tb["free_grip"]).max()),
        "grip_diff_after_1_step_max": float(np.abs(ta["free_grip"][:, 1] - tb["free_grip"][:, 1]).max()),
        "finger_diff_max": float(np.abs(ta["free_fingers"] - tb["free_fingers"]).max())}
    sa, sb = ta["closed_success"], tb["closed_success"]
    paired["closed_loop_pick"] = {
        "success_both": int((sa & sb).sum()), f"success_only_{a}": int((sa & ~sb).sum()),
        f"success_only_{b}": int((~sa & sb).sum()),
        "phase_sequences_identical": int((ta["closed_phases"] == tb["closed_phases"]).all(axis=1).sum())}
    return paired


def compare(tags: list[str], references: list[str], out: Path) -> None:
    a, b = tags
    stats = {t: json.loads((DATA / f"stats_{t}.json").read_text()) for t in [*tags, *references]}
    traj = {t: np.load(DATA / f"traj_{t}.npz") for t in [*tags, *references]}
    result = {"versions": {t: stats[t]["mujoco"] for t in tags}, "per_version": {}, "paired": {}}

    # model numbers
    mismatches = []

    def walk(x, y, path):
        if isinstance(x, dict):
            for k in x:
                walk(x[k], y.get(k), f"{path}.{k}")
        elif isinstance(x, list):
            if not np.allclose(np.array(x, float), np.array(y, float), rtol=1e-12, atol=0):
                mismatches.append(path)
        elif x != y and not (isinstance(x, float) and np.isclose(x, y, rtol=1e-12, atol=0)):
            mismatches.append(path)
    walk(stats[a]["model"], stats[b]["model"], "model")
    result["model_numbers_compared"] = "see stats_<tag>.json 'model': sizes, opt, finger/object/table geom " \
                                       "friction/solref/solimp/condim/margin, finger joints, actuator gains, " \
                                       "body masses, weld data"
    result["model_mismatches"] = mismatches
    for t in tags:
        result["per_version"][t] = stats[t]["experiments"]
    ta, tb = traj[a], traj[b]
    paired = _paired(ta, tb, a, b)
    g0 = np.abs(ta["scripted_grip"][0] - tb["scripted_grip"][0]).max(axis=1)
    b0 = np.abs(ta["scripted_block"][0] - tb["scripted_block"][0]).max(axis=1)
    paired["scripted_episode0_per_step"] = {"grip_max_abs_diff": g0.tolist(), "block_max_abs_diff": b0.tolist(),
                                           f"block_z_{a}": ta["scripted_block"][0, :, 2].tolist(),
                                           f"block_z_{b}": tb["scripted_block"][0, :, 2].tolist()}
    result["paired"] = paired
    result["references"] = {}
    for r in references:
        result["references"][r] = {
            "what": f"{stats[r]['mujoco']} with every block start moved by {stats[r]['perturb_block_x_m']} m in x, "
                    f"paired with {a}: how far a tiny change alone (contact chaos) takes the same episodes",
            "per_version": stats[r]["experiments"], "paired_with_" + a: _paired(ta, traj[r], a, r)}
    out.write_text(json.dumps(result, indent=2) + "\n")

    # print
    print(f"model numbers differing between {a} and {b}: {mismatches or 'none'}")
    cols = [*tags, *references]
    keys = ("raised", "held", "held_at_end", "lifted_10cm", "max_lift_median", "max_lift_median_of_raised",
            "final_lift_median", "xy_moved_median", "final_finger_gap_median", "episodes_with_mujoco_warnings")
    for name in ("scripted", "random"):
        print(f"\n{name} open loop ({stats[a]['experiments'][name]['episodes']} episodes)")
        for k in keys:
            print(f"  {k:30s} " + "  ".join(f"{t}: {_fmt(stats[t]['experiments'][name][k])}" for t in cols))
        print(f"  paired {a} vs {b}:", paired[name])
        for r in references:
            print(f"  paired {a} vs {r}:", result["references"][r]["paired_with_" + a][name])
    print("\nclosed-loop pick successes:", {t: stats[t]["experiments"]["closed_loop_pick"]["success"] for t in cols},
          paired["closed_loop_pick"])
    print("closed-loop final lift:", {t: stats[t]["experiments"]["closed_loop_pick"]["final_lift"] for t in tags})
    print("free space:", paired["free_space"])
    print("scripted episode 0, per step max |grip diff|:", np.array2string(g0, precision=2, max_line_width=200))
    print("scripted episode 0, per step max |block diff|:", np.array2string(b0, precision=2, max_line_width=200))
    print(f"wrote {out}")


def _fmt(v):
    return f"{v:.4f}" if isinstance(v, float) else str(v)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="mode", required=True)
    p = sub.add_parser("actions")
    p.add_argument("--episodes", type=int, default=200)
    p = sub.add_parser("run")
    p.add_argument("--tag", default=None, help="output tag (default: the mujoco version)")
    p.add_argument("--perturb", type=float, default=0.0, help="move every block start by this much in x (m)")
    p.add_argument("--closed", type=int, default=20, help="closed-loop pick resets")
    p.add_argument("--free", type=int, default=20, help="contact-free replays of the scripted actions")
    p.add_argument("--weld", choices=("native", "mujoco2"), default="native",
                   help="mujoco2: the weld of MuJoCo 2.x, as ghgg's scene field gripper_weld = \"mujoco2\"")
    p = sub.add_parser("compare")
    p.add_argument("tags", nargs=2)
    p.add_argument("--reference", nargs="*", default=[], help="runs (tags) of the first version with perturbed "
                   "starts, compared episode by episode with it as a chaos reference")
    p.add_argument("--out", type=Path, default=RESULTS / "mujoco_versions.json")
    args = parser.parse_args()
    if args.mode == "actions":
        make_actions(args.episodes)
    elif args.mode == "run":
        run(args.tag, args.perturb, args.closed, args.free, args.weld)
    else:
        compare(args.tags, args.reference, args.out)


if __name__ == "__main__":
    main()
