"""`FetchBatch`: N Fetch environments of one scene in one object, stepped together on a thread pool.

The semantics are those of Gymnasium-Robotics' Fetch tasks (``fetch_env.py``, ``mujoco_utils.py``); the batch
replaces their per-env Python with array code over all envs and MuJoCo's C thread pool (``mujoco.batch.Batch``).

Action (shape [4], clipped to [-1, 1]):

| index | meaning                                                                                         |
|-------|-------------------------------------------------------------------------------------------------|
| 0:3   | gripper displacement, x `scene.action_scale` m (0.05) per env step: the mocap is put at the      |
|       | gripper_link body pose plus this delta (``reset_mocap2body_xpos`` then ``mocap_set_action``) and |
|       | held for `scene.n_substeps` physics substeps; orientation fixed (body quat + [1, 0, 1, 0])        |
| 3     | finger command: both finger position actuators get ctrl = finger qpos + action[3] (FREE);        |
|       | BLOCKED: fingers commanded closed (ctrl = 0) and reset to qpos 0 after every step, whatever     |
|       | action[3] (Gymnasium's block_gripper)                                                            |

Observation (shape [25], float64; every velocity times the env step time `scene.step_time` = 0.04 s):

| index | content                                        | index | content                                     |
|-------|------------------------------------------------|-------|---------------------------------------------|
| 0:3   | gripper site position (m)                      | 14:17 | object lin. velocity - gripper lin. velocity |
| 3:6   | object position (m) = achieved_goal            | 17:20 | object angular velocity                     |
| 6:9   | object - gripper position                      | 20:23 | gripper linear velocity                     |
| 9:11  | finger joint positions (r, l)                  | 23:25 | finger joint velocities (r, l)              |
| 11:14 | object rotation: Euler angles of its site frame, Gymnasium's ``rotations.mat2euler`` convention |

Observations describe the state after the last substep (positions and velocities recomputed there, as after
Gymnasium's ``mj_forward``), not the state one substep earlier that ``mj_step`` leaves in MjData. A scene with
``forward_after_step = false`` observes the positions one substep old instead, as the authors' mujoco-py did.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Sequence
from typing import NamedTuple, Union

import mujoco
import numpy as np

from ghgg.envs.scenes import GripperMode, Scene, SceneError
from ghgg.envs.sim.model import (
    FINGER_JOINTS,
    GRIP_SITE,
    GRIPPER_BODY,
    build_model,
    finger_actuator_joint_qpos_adr,
    id_of,
    sensor_slices,
)

try:
    from mujoco.batch import Batch as _MjBatch
except ImportError:  # mujoco < 4.0
    _MjBatch = None

OBS_DIM = 25
GOAL_DIM = 3
ACTION_DIM = 4
# Gymnasium-Robotics FetchPush / FetchPickAndPlace initial robot joints (push.py, pick_and_place.py).
INITIAL_QPOS = {"robot0:slide0": 0.405, "robot0:slide1": 0.48, "robot0:slide2": 0.0}
# Gymnasium-Robotics' fixed end-effector rotation, added to the body quaternion (then normalised).
GRIPPER_ROTATION = np.array([1.0, 0.0, 1.0, 0.0])
# The position sensors whose values mujoco-py's MjSim.step left one substep old (`ScenePhysics.forward_after_step`).
LAGGING_SENSORS = ("grip_pos", "object_pos", "object_axes", "gripper_link_pos", "gripper_link_quat")
SETUP_STEPS = 10  # env steps that drive the gripper to scene.gripper_start at construction (`_env_setup`)
MAX_OBJECT_DRAWS = 1000  # rejection-sampling limit for object_min_gripper_distance
_EPS4 = np.finfo(np.float64).eps * 4.0  # as gymnasium_robotics.utils.rotations

_INTEGRATION = int(mujoco.mjtState.mjSTATE_INTEGRATION)
_STAGE_VEL = int(mujoco.mjtStage.mjSTAGE_VEL)

SeedLike = Union[None, int, Sequence[Union[int, Sequence[int], np.random.Generator]]]


class StepResult(NamedTuple):
    """What `FetchBatch.step` returns, for all N envs.

    Attributes:
      observation: {"observation": (N, 25), "achieved_goal": (N, 3), "desired_goal": (N, 3)}, float64, new arrays.
      reward: (N,) float32, `scene.compute_reward(achieved_goal, desired_goal)` (0 or -1).
      success: (N,) bool, `scene.is_success(achieved_goal, desired_goal)`.
    """

    observation: dict[str, np.ndarray]
    reward: np.ndarray
    success: np.ndarray


def euler_from_axes(axes: np.ndarray) -> np.ndarray:
    """Euler angles of rotation matrices given by their columns, as Gymnasium-Robotics' ``rotations.mat2euler``.

    Args:
      axes: (..., 9): the matrix columns x, y, z (MuJoCo FRAMEXAXIS, FRAMEYAXIS, FRAMEZAXIS sensors).

    Returns:
      (..., 3) float64 Euler angles (rad).
    """
    axes = np.asarray(axes, dtype=np.float64)
    # mat[r, c] = axes[3 * c + r]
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


class FetchBatch:
    """N Fetch environments of one scene, stepped together.

    Each env is one simulation of a `mujoco.batch.Batch`, whose state row (``mjSTATE_INTEGRATION``: time, qpos,
    qvel, act, warmstart, ctrl, mocap pose, ...) is the env's whole state. A step writes the controls of all envs
    into their rows with array code, then one call advances every env by ``scene.n_substeps`` ``mj_step``s and
    recomputes positions, velocities and sensors at the new state; the observation is a slice of ``sensordata``.

    Warm-starting: MuJoCo seeds each substep's constraint solver with the previous substep's accelerations
    (``qacc_warmstart``). That is part of each env's state row, loaded with it and saved back, so an env continues
    from its own warmstart exactly as a single ``mj_step`` loop does and never from another env that ran on the same
    thread. Batch-of-N and N batches of one therefore give identical trajectories, bit for bit, at any thread
    count, with warmstart on as in the Fetch assets. A reset zeroes it, as Gymnasium's ``mj_resetData`` does.

    Setup (once, as Gymnasium's ``_env_setup``): the robot's slides are set to `INITIAL_QPOS`, the mocap is put so
    that the grip site settles at ``scene.gripper_start`` (corrected for the site's offset from the gripper_link
    body) and `SETUP_STEPS` env steps are run, with contacts off so that the arm's path cannot snag on an obstacle.
    That settled state is stored; every reset restores it, puts the object (identity orientation, at rest) at a
    uniform draw from ``scene.object_start`` (redrawn while its xy is closer than
    ``scene.object_min_gripper_distance`` to ``scene.gripper_start``) and draws a goal from ``scene.goal``, both from
    the env's own ``np.random.Generator``.

    Engine: ``mujoco.batch.Batch`` (persistent: one MjData per env) rather than ``mujoco.rollout``. On the same
    recorded Labyrinth steps both run at the same speed (benchmarks/sim_throughput.py: ``engine_only`` vs
    ``physics_limit``), but rollout's state (mjSTATE_FULLPHYSICS) holds neither the warmstart nor, in mujoco 4, the
    mocap pose, so each call would restart the solver cold and the mocap pose would have to be carried outside;
    its sensordata is one substep old; and it copies out all 20 substeps' states and sensors. The
    mjSTATE_INTEGRATION rows carry all of that.

    Threading: the simulations run on ``nthread`` threads including the caller's, in C, with the GIL released. A
    FetchBatch must not be used from several Python threads at once.

    Attributes:
      scene: the Scene.
      model: the compiled MjModel (`ghgg.envs.sim.build_model`); the batch steps a copy, so editing it has no effect.
      num_envs: N.
      obs_dim: 25.
      goal_dim: 3.
      action_dim: 4.
      engine_seconds: wall time spent inside MuJoCo by `step` (substeps and the blocked fingers' forward) since
        construction; the rest of a step's time is the Python around it (benchmarks/iteration.py splits them).
    """

    obs_dim = OBS_DIM
    goal_dim = GOAL_DIM
    action_dim = ACTION_DIM

    def __init__(self, scene: Scene, num_envs: int, *, nthread: int = 2):
        """Build the model, settle the gripper and allocate N simulations.

        Args:
          scene: the Scene (`ghgg.envs.scenes.SCENES[name]` for a built-in one, `ghgg.envs.checks.load_scene` for a
            name or a .toml file).
          num_envs: N >= 1.
          nthread: threads including the caller's (at most N are used); 1 runs on the calling thread.

        Raises:
          ValueError: num_envs or nthread is not a positive integer.
          ImportError: mujoco is older than 4.0 (no ``mujoco.batch``).
        """
        if _MjBatch is None:
            raise ImportError(f"ghgg.envs.sim needs mujoco >= 4.0 for mujoco.batch; found mujoco {mujoco.__version__}")
        for name, value in (("num_envs", num_envs), ("nthread", nthread)):
            if not isinstance(value, (int, np.integer)) or isinstance(value, bool) or value < 1:
                raise ValueError(f"{name}: expected an integer >= 1, found {value!r}")
        if not isinstance(scene, Scene):
            raise TypeError(f"FetchBatch: expected a Scene, found {scene!r}; load a name or a .toml file with "
                            f"ghgg.envs.checks.load_scene")
        self.scene = scene
        self.num_envs = int(num_envs)
        self.model = build_model(self.scene)
        m = self.model
        self._slices = sensor_slices(m)
        obj_joint = id_of(m, mujoco.mjtObj.mjOBJ_JOINT, "object0:joint")
        self._obj_qadr = int(m.jnt_qposadr[obj_joint])
        self._obj_dadr = int(m.jnt_dofadr[obj_joint])
        self._actuator_qadr = finger_actuator_joint_qpos_adr(m)  # (nu,)
        self._free_gripper = self.scene.gripper is GripperMode.FREE
        # Without a forward pass after a step (mujoco-py), these positions are read as the last substep left them.
        self._lagging_columns = np.concatenate([np.arange(self._slices[name].start, self._slices[name].stop)
                                                for name in LAGGING_SENSORS])
        self._lags = self._free_gripper and not self.scene.physics.forward_after_step
        self._lagging_values: np.ndarray | None = None  # (N, columns) once a step has left them lagging
        self._step_time = self.scene.step_time
        self._initial_state = self._settle()  # (nstate,)

        self._batch = _MjBatch(m, self.num_envs, nthread=min(int(nthread), self.num_envs), persistent=True)
        b = self._batch
        # Bind before the first call: a derived field bound later stays zero until the next call.
        self._sensordata = b.bind("sensordata")  # (N, nsensordata), refreshed by every call, read-only
        self._qpos = b.bind("qpos")  # (N, nq), views of the state rows
        self._ctrl = b.bind("ctrl")  # (N, nu)
        self._mocap_pos = b.bind("mocap_pos")  # (N, 1, 3)
        self._mocap_quat = b.bind("mocap_quat")  # (N, 1, 4)
        self._qvel = b.bind("qvel")  # (N, nv)
        self._warning = b.warning  # (N, mjNWARNING, 2) int32: [lastinfo, number] per warning kind, live
        self._warnings_seen = self._warning[:, :, 1].copy()
        b.state[:] = self._initial_state
        b.forward(stage=_STAGE_VEL)

        self._goals = np.tile(np.asarray(self.scene.goal.region().center, np.float64), (self.num_envs, 1))
        self._rngs = [np.random.default_rng() for _ in range(self.num_envs)]
        self._needs_reset = np.ones(self.num_envs, dtype=bool)
        self.engine_seconds = 0.0
        self._gather_index, self._gather_scale = self._observation_gather()

    # ------------------------------------------------------------------------------------------------ setup

    def _settle(self) -> np.ndarray:
        """Drive the gripper to scene.gripper_start (`_env_setup`); return the settled mjSTATE_INTEGRATION row."""
        m = self.model
        d = mujoco.MjData(m)
        for name, value in INITIAL_QPOS.items():
            d.qpos[m.jnt_qposadr[id_of(m, mujoco.mjtObj.mjOBJ_JOINT, name)]] = value
        mujoco.mj_forward(m, d)
        site = id_of(m, mujoco.mjtObj.mjOBJ_SITE, GRIP_SITE)
        if m.site_bodyid[site] != id_of(m, mujoco.mjtObj.mjOBJ_BODY, GRIPPER_BODY):
            raise ValueError(f"site {GRIP_SITE} is expected on body {GRIPPER_BODY}")
        quat = GRIPPER_ROTATION / np.linalg.norm(GRIPPER_ROTATION)
        offset = np.empty(3)
        mujoco.mju_rotVecQuat(offset, m.site_pos[site], quat)  # site position relative to the body, world frame
        d.mocap_pos[0] = np.asarray(self.scene.gripper_start, np.float64) - offset
        d.mocap_quat[0] = quat
        flags = m.opt.disableflags
        m.opt.disableflags = flags | int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
        try:
            mujoco.mj_step(m, d, nstep=SETUP_STEPS * self.scene.n_substeps)
        finally:
            m.opt.disableflags = flags
        mujoco.mj_forward(m, d)
        # The reset state: the settled robot, its fingers at scene.physics.finger_start if given; object at the start
        # centre
        # at rest; warmstart and controls zeroed as mj_resetData leaves them (a step overwrites the controls before
        # they act).
        for joint, opening in zip(FINGER_JOINTS, self.scene.physics.finger_start or ()):
            d.qpos[m.jnt_qposadr[id_of(m, mujoco.mjtObj.mjOBJ_JOINT, joint)]] = opening
        d.qpos[self._obj_qadr:self._obj_qadr + 7] = (*self.scene.object_start.center, 1.0, 0.0, 0.0, 0.0)
        d.qvel[self._obj_dadr:self._obj_dadr + 6] = 0.0
        d.qacc_warmstart[:] = 0.0
        d.ctrl[:] = 0.0
        state = np.empty(mujoco.mj_stateSize(m, _INTEGRATION))
        mujoco.mj_getState(m, d, state, _INTEGRATION)
        return state

    def _observation_gather(self) -> tuple[np.ndarray, np.ndarray]:
        """sensordata columns and scale factors that fill the 25 observation entries in one gather (see
        `_observation`); the rotation entries (11:14) are gathered as zeros' placeholders and overwritten."""
        s, dt = self._slices, self._step_time
        def cols(name: str) -> list[int]:
            return list(range(s[name].start, s[name].stop))
        index = (cols("grip_pos") + cols("object_pos") + cols("object_pos") + cols("finger_qpos")
                 + cols("object_pos") + cols("object_linvel") + cols("object_angvel") + cols("grip_linvel")
                 + cols("finger_qvel"))
        scale = np.array([1.0] * 14 + [dt] * 11)
        return np.array(index, dtype=np.intp), scale

    # ------------------------------------------------------------------------------------------------ API

    @property
    def goals(self) -> np.ndarray:
        """(N, 3) float64 copy of the desired goals."""
        return self._goals.copy()

    @property
    def rngs(self) -> tuple[np.random.Generator, ...]:
        """Each env's random generator (object start and goal draws), for checkpointing."""
        return tuple(self._rngs)

    def reset(self, seed: SeedLike = None, env_ids: Sequence[int] | np.ndarray | None = None, *,
              object_positions: np.ndarray | None = None, goals: np.ndarray | None = None
              ) -> dict[str, np.ndarray]:
        """Reset all envs, or the envs env_ids; the others keep their state, goal and generator.

        Args:
          seed: None keeps each reset env's generator; an int s gives the env at position k of the reset
            ``np.random.default_rng([s, k])``; a sequence gives one entry per reset env: a seed for
            ``np.random.default_rng`` (an int or a sequence of ints) or a ``np.random.Generator`` used as is.
          env_ids: (k,) distinct env indices, or None for all N.
          object_positions: (k, 3) object starts to use instead of drawing them (a trainer's own task draws).
          goals: (k, 3) goals to use instead of drawing them.

        Returns:
          The observation dict of all N envs: {"observation": (N, 25), "achieved_goal": (N, 3),
          "desired_goal": (N, 3)}, float64, new arrays.

        Raises:
          ValueError: bad env_ids or seed.
          ghgg.envs.scenes.SceneError: no object start far enough from the gripper in `MAX_OBJECT_DRAWS` draws.
        """
        ids = self._check_ids(env_ids)
        rngs = _generators(seed, len(ids))
        if rngs is not None:
            for k, i in enumerate(ids):
                self._rngs[i] = rngs[k]
        if len(ids) == 0:
            return self.observe()
        given = {"object_positions": object_positions, "goals": goals}
        for name, value in given.items():
            if value is not None and (np.shape(value) != (len(ids), 3) or not np.isfinite(value).all()):
                raise ValueError(f"{name}: expected finite values of shape ({len(ids)}, 3) = (len(env_ids) or "
                                 f"num_envs, 3), found {np.shape(value)}")
        starts = np.empty((len(ids), 3)) if object_positions is None else np.asarray(object_positions, np.float64)
        goals = np.empty((len(ids), 3)) if goals is None else np.asarray(goals, np.float64)
        for k, i in enumerate(ids):  # per env: its object start, then its goal (Gymnasium's order)
            if object_positions is None:
                starts[k] = self._draw_object_start(self._rngs[i])
            if given["goals"] is None:
                goals[k] = self.scene.goal.sample(self._rngs[i], 1)[0]
        state = self._batch.state
        state[ids] = self._initial_state
        self._qpos[ids, self._obj_qadr:self._obj_qadr + 3] = starts
        self._goals[ids] = goals
        self._batch.forward(np.sort(ids), stage=_STAGE_VEL)  # mujoco.batch wants sorted ids
        self._catch_up_lagging(ids)
        self._needs_reset[ids] = False
        return self.observe()

    def step(self, actions: np.ndarray) -> StepResult:
        """Advance every env by one env step (`scene.n_substeps` physics substeps). No auto-reset.

        Args:
          actions: (N, 4) actions (see the module docstring), clipped to [-1, 1].

        Returns:
          StepResult(observation, reward (N,) float32, success (N,) bool) against the current desired goals.

        Warns:
          RuntimeWarning: MuJoCo raised a warning in some envs (they are listed), e.g. an unstable simulation.

        Raises:
          ValueError: actions of another shape, or not finite (the env ids are listed).
          RuntimeError: an env was never reset.
        """
        if self._batch is None:
            raise RuntimeError("the FetchBatch was closed")
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != (self.num_envs, ACTION_DIM):
            raise ValueError(f"actions: expected shape ({self.num_envs}, {ACTION_DIM}) = (num_envs, action_dim), "
                             f"found {a.shape}")
        if not np.isfinite(a).all():
            bad = np.flatnonzero(~np.isfinite(a).all(axis=1))
            raise ValueError(f"actions: expected finite values, found NaN or inf for env ids {bad.tolist()}")
        if self._needs_reset.any():
            raise RuntimeError(f"envs {np.flatnonzero(self._needs_reset).tolist()} were never reset; call "
                               "reset() before step()")
        a = np.clip(a, -1.0, 1.0)
        sd, s = self._seen_sensordata(), self._slices
        # mocap_set_action after reset_mocap2body_xpos: the welded body's pose plus the deltas.
        np.add(sd[:, s["gripper_link_pos"]], a[:, :3] * self.scene.action_scale, out=self._mocap_pos[:, 0])
        quat = sd[:, s["gripper_link_quat"]] + GRIPPER_ROTATION  # (N, 4)
        quat /= np.sqrt(np.einsum("ij,ij->i", quat, quat))[:, None]
        self._mocap_quat[:, 0] = quat
        if self._free_gripper:
            # ctrl_set_action for position actuators: target = current joint qpos + command.
            np.add(self._qpos[:, self._actuator_qadr], a[:, 3:4], out=self._ctrl)
        else:
            self._ctrl[:] = 0.0  # Gymnasium's block_gripper zeroes the finger command
        engine_start = time.perf_counter()
        if self._lags:
            # Positions as the last substep computed them before integrating: those of the state one substep back.
            if self.scene.n_substeps > 1:
                self._batch.step(nstep=self.scene.n_substeps - 1, stage=_STAGE_VEL)
            lagging = self._sensordata[:, self._lagging_columns]  # a copy
            self._batch.step(nstep=1, stage=_STAGE_VEL)
            self._lagging_values = lagging
        else:
            self._batch.step(nstep=self.scene.n_substeps, stage=_STAGE_VEL)
        if not self._free_gripper:
            # Gymnasium's block_gripper (_step_callback): the finger joints are put back to 0 after every step.
            # The closed-position command alone is not enough: a block pressed between the fingers pries them
            # open against their actuators and is then pinched and carried (over the Labyrinth walls).
            self._qpos[:, self._actuator_qadr] = 0.0
            self._batch.forward(stage=_STAGE_VEL)
        self.engine_seconds += time.perf_counter() - engine_start
        if not np.array_equal(self._warning[:, :, 1], self._warnings_seen):
            self._report_mujoco_warnings()
        obs = self.observe()
        reward = self.scene.compute_reward(obs["achieved_goal"], obs["desired_goal"])
        success = self.scene.is_success(obs["achieved_goal"], obs["desired_goal"])
        return StepResult(obs, reward, success)

    def observe(self) -> dict[str, np.ndarray]:
        """The current observation dict of all N envs (as `reset` returns), without stepping.

        Returns:
          {"observation": (N, 25), "achieved_goal": (N, 3), "desired_goal": (N, 3)}, float64, new arrays.
        """
        sd = self._seen_sensordata()
        obs = np.take(sd, self._gather_index, axis=1)  # (N, 25): positions and raw velocities, see the table
        obs *= self._gather_scale  # velocities x step time (Gymnasium scales each velocity before subtracting)
        obs[:, 6:9] -= obs[:, 0:3]  # object - gripper position
        obs[:, 14:17] -= obs[:, 20:23]  # object - gripper linear velocity (both already x dt)
        obs[:, 11:14] = euler_from_axes(sd[:, self._slices["object_axes"]])
        return {"observation": obs, "achieved_goal": obs[:, 3:6].copy(), "desired_goal": self._goals.copy()}

    def _seen_sensordata(self) -> np.ndarray:
        """sensordata as a step observes it: with the positions one substep old where the scene says so."""
        if self._lagging_values is None:
            return self._sensordata
        sd = self._sensordata.copy()
        sd[:, self._lagging_columns] = self._lagging_values
        return sd

    def _catch_up_lagging(self, ids: np.ndarray) -> None:
        """After a forward pass of envs ids (a reset, a teleport) their positions are seen as they are, as
        mujoco-py's ``MjSim.forward`` left them."""
        if self._lagging_values is not None:
            self._lagging_values[ids] = self._sensordata[np.ix_(ids, self._lagging_columns)]

    def get_states(self) -> np.ndarray:
        """(N, nstate) copy of each env's ``mjSTATE_INTEGRATION`` row, in ``mj_getState`` order.

        The whole simulator state of an env (time, qpos, qvel, warmstart, ctrl, mocap pose, ...); with `goals` and
        `rngs` it is everything the env carries. ``mj_setState(model, data, row, mjSTATE_INTEGRATION)`` loads one.
        """
        if self._batch is None:
            raise RuntimeError("the FetchBatch was closed")
        return self._batch.state.copy()

    def set_goals(self, goals: np.ndarray, env_ids: Sequence[int] | np.ndarray | None = None) -> None:
        """Override the desired goals of all envs, or of env_ids (e.g. a curriculum's exploration goals).

        Args:
          goals: (k, 3) goals, k = N or len(env_ids).
          env_ids: (k,) distinct env indices, or None for all N.

        Raises:
          ValueError: wrong shape, non-finite goals or bad env_ids.
        """
        ids = self._check_ids(env_ids)
        g = np.asarray(goals, dtype=np.float64)
        if g.shape != (len(ids), GOAL_DIM):
            raise ValueError(f"goals: expected shape ({len(ids)}, {GOAL_DIM}) = (len(env_ids) or num_envs, "
                             f"goal_dim), found {g.shape}")
        if not np.isfinite(g).all():
            raise ValueError("goals: expected finite values, found NaN or inf")
        self._goals[ids] = g

    def set_object_positions(self, positions: np.ndarray, env_ids: Sequence[int] | np.ndarray | None = None
                             ) -> dict[str, np.ndarray]:
        """Teleport the object of all envs, or of env_ids, to positions (identity orientation, at rest).

        Meant for tests and scripted evaluations; the physics resolves any overlap on the next step.

        Args:
          positions: (k, 3) object centres (m), k = N or len(env_ids).
          env_ids: (k,) distinct env indices, or None for all N.

        Returns:
          The observation dict of all N envs.

        Raises:
          ValueError: wrong shape, non-finite positions or bad env_ids.
        """
        ids = self._check_ids(env_ids)
        p = np.asarray(positions, dtype=np.float64)
        if p.shape != (len(ids), 3) or not np.isfinite(p).all():
            raise ValueError(f"positions: expected finite values of shape ({len(ids)}, 3), found {p.shape}")
        self._qpos[ids, self._obj_qadr:self._obj_qadr + 7] = np.concatenate(
            [p, np.tile([1.0, 0.0, 0.0, 0.0], (len(ids), 1))], axis=1)
        self._qvel[ids, self._obj_dadr:self._obj_dadr + 6] = 0.0
        self._batch.forward(np.sort(ids), stage=_STAGE_VEL)  # mujoco.batch wants sorted ids
        self._catch_up_lagging(ids)
        return self.observe()

    def object_robot_penetration(self) -> np.ndarray:
        """(N,) deepest overlap (m) of the cube with any robot geom (fingers, palm) in each env, 0 where none.

        The paper scenes start the fingertips on the table at the object-start centre, as the authors do, so the
        cube often starts inside the fingers; MuJoCo's soft contact pushes it out during the first steps.
        """
        m = self.model
        cube = id_of(m, mujoco.mjtObj.mjOBJ_GEOM, "object0")
        robot = np.array([(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(b)) or "").startswith("robot0:")
                          for b in m.geom_bodyid])
        depth = np.zeros(self.num_envs)
        for i in range(self.num_envs):
            data = self.get_data(i)
            mujoco.mj_forward(m, data)
            for contact in data.contact[:data.ncon]:
                pair = (int(contact.geom1), int(contact.geom2))
                if cube in pair and robot[pair[1] if pair[0] == cube else pair[0]]:
                    depth[i] = max(depth[i], -float(contact.dist))
        return depth

    def get_data(self, env_id: int) -> mujoco.MjData:
        """A new MjData holding env env_id's whole current data (for rendering or inspection)."""
        self._check_ids([env_id])
        return self._batch.get_data(int(env_id))

    def close(self) -> None:
        """Free the simulations; the batch cannot step afterwards."""
        self._batch = None

    def __enter__(self) -> FetchBatch:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------------------------------------------ helpers

    def _check_ids(self, env_ids: Sequence[int] | np.ndarray | None) -> np.ndarray:
        if self._batch is None:
            raise RuntimeError("the FetchBatch was closed")
        if env_ids is None:
            return np.arange(self.num_envs)
        ids = np.asarray(env_ids)
        if ids.ndim != 1 or (ids.size and not np.issubdtype(ids.dtype, np.integer)):
            raise ValueError(f"env_ids: expected a 1-D sequence of integer env indices, found {env_ids!r}")
        ids = ids.astype(np.intp)
        bad = ids[(ids < 0) | (ids >= self.num_envs)]
        if bad.size:
            raise ValueError(f"env_ids: indices must lie in [0, {self.num_envs}), found {bad.tolist()}")
        if np.unique(ids).size != ids.size:
            raise ValueError(f"env_ids: expected distinct indices, found {ids.tolist()}")
        return ids

    def _report_mujoco_warnings(self) -> None:
        """Warn (RuntimeWarning) about the MuJoCo warnings of the last step, e.g. mjWARN_BADQACC: MuJoCo found the
        simulation unstable and reset it to the model's defaults, so that env needs a reset."""
        number = self._warning[:, :, 1].copy()
        envs, kinds = np.nonzero(number > self._warnings_seen)
        self._warnings_seen = number
        found = sorted({(int(k), mujoco.mjtWarning(int(k)).name) for k in kinds})
        warnings.warn(f"MuJoCo warned in envs {sorted(set(envs.tolist()))}: {[name for _, name in found]}; MuJoCo "
                      "resets an unstable simulation (mjWARN_BADQPOS / BADQVEL / BADQACC) to the model defaults, "
                      "so reset those envs", RuntimeWarning, stacklevel=3)

    def _draw_object_start(self, rng: np.random.Generator) -> np.ndarray:
        gripper_xy = np.asarray(self.scene.gripper_start[:2], np.float64)
        for _ in range(MAX_OBJECT_DRAWS):
            start = self.scene.object_start.sample(rng, 1)[0]
            if math.dist(start[:2], gripper_xy) >= self.scene.object_min_gripper_distance:
                return start
        raise SceneError(f"object_min_gripper_distance: no object start in {MAX_OBJECT_DRAWS} draws from "
                         f"object_start lies {self.scene.object_min_gripper_distance} m from the gripper start "
                         f"{self.scene.gripper_start} in xy; lower the distance or widen object_start")


def _generators(seed: SeedLike, n: int) -> list[np.random.Generator] | None:
    """One Generator per reset env from `FetchBatch.reset`'s seed argument, or None to keep the current ones."""
    if seed is None:
        return None
    if isinstance(seed, (bool, np.bool_)):
        raise ValueError(f"seed: expected None, an int or a sequence of seeds, found {seed!r}")
    if isinstance(seed, (int, np.integer)):
        if seed < 0:
            raise ValueError(f"seed: expected a non-negative int, found {seed}")
        return [np.random.default_rng([int(seed), k]) for k in range(n)]
    if isinstance(seed, np.random.Generator) or not isinstance(seed, Sequence | np.ndarray):
        raise ValueError(f"seed: expected None, an int or a sequence of one seed per reset env, found {seed!r}")
    if len(seed) != n:
        raise ValueError(f"seed: expected one seed per reset env ({n}), found {len(seed)}")
    out = []
    for k, entry in enumerate(seed):
        if isinstance(entry, np.random.Generator):
            out.append(entry)
            continue
        try:
            out.append(np.random.default_rng(entry))
        except (TypeError, ValueError) as error:
            raise ValueError(f"seed[{k}]: expected a non-negative int, a sequence of them or a Generator, "
                             f"found {entry!r}") from error
    return out


__all__ = ["ACTION_DIM", "GOAL_DIM", "OBS_DIM", "FetchBatch", "StepResult", "euler_from_axes"]
