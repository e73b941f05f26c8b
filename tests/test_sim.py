"""ghgg.envs.sim: the model of a scene and FetchBatch (Gymnasium-Robotics Fetch semantics, batched)."""

from __future__ import annotations

import dataclasses
import time

import mujoco
import numpy as np
import pytest

from ghgg.envs.scenes import FETCH_PUSH_LABYRINTH, OBJECT_REST_Z, SCENES, GripperMode, GripperWeld, SceneError
from ghgg.envs.sim import FetchBatch, build_model, euler_from_axes, sensor_slices
from ghgg.envs.sim.model import GRIP_SITE, GRIPPER_BODY, OBJECT_SITE

STEP_TIME = 0.04


# ------------------------------------------------------------------------------------------------ helpers

def push_policy(obs: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """Scripted pusher over a batch: go above the point behind the block (opposite to the goal), descend, push.

    obs [N, 25], goal [N, 3] -> actions [N, 4]; proportional control saturating at 5 cm of error.
    """
    p, o = obs[:, 0:3], obs[:, 3:6]
    u = goal[:, :2] - o[:, :2]
    u = u / np.maximum(np.linalg.norm(u, axis=1, keepdims=True), 1e-9)  # block -> goal direction
    rel = p[:, :2] - o[:, :2]
    along = np.sum(rel * u, axis=1)  # < 0: gripper behind the block
    lateral = np.abs(rel[:, 0] * u[:, 1] - rel[:, 1] * u[:, 0])
    behind = o[:, :2] - 0.06 * u
    at_behind = np.linalg.norm(p[:, :2] - behind, axis=1) < 0.01
    push = (along < -0.02) & (lateral < 0.01) & (p[:, 2] < o[:, 2] + 0.02)
    target = np.empty_like(p)
    target[:, :2], target[:, 2] = behind, o[:, 2] + 0.06  # approach from above
    lift = (p[:, 2] < o[:, 2] + 0.04) & ~at_behind & ~push
    target[lift, :2] = p[lift, :2]  # lift straight up before moving over the block
    descend = at_behind & ~push
    target[descend, 2] = o[descend, 2]
    target[push, :2] = goal[push, :2] - 0.045 * u[push]  # the block's centre ends at the goal
    target[push, 2] = o[push, 2]
    action = np.zeros((len(p), 4))
    action[:, :3] = np.clip((target - p) * 20.0, -1.0, 1.0)
    return action


def drive_to(batch: FetchBatch, obs: dict, target: np.ndarray, steps: int) -> dict:
    """Move env 0's gripper toward target with proportional actions; return the last observation dict."""
    for _ in range(steps):
        action = np.zeros((batch.num_envs, 4))
        action[0, :3] = np.clip((target - obs["observation"][0, 0:3]) * 20.0, -1.0, 1.0)
        obs = batch.step(action).observation
    return obs


def site_velocity(model: mujoco.MjModel, data: mujoco.MjData, site: str) -> np.ndarray:
    """[angular 3, linear 3] world-frame velocity of a site (what Gymnasium's get_site_xvelr / xvelp give)."""
    out = np.empty(6)
    mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_SITE,
                             mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site), out, 0)
    return out


# ------------------------------------------------------------------------------------------------ model

@pytest.mark.parametrize("name", sorted(SCENES))
def test_model_matches_the_scene(name):
    scene = SCENES[name]
    model = build_model(scene)
    assert model.opt.timestep == scene.timestep
    assert not model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_WARMSTART
    for kind, boxes in (("table", scene.tables), ("obstacle", scene.obstacles)):
        for i, box in enumerate(boxes):
            geom = model.geom(f"{kind}{i}")
            np.testing.assert_allclose(geom.size, box.half_size)
            np.testing.assert_allclose(model.body(f"{kind}{i}").pos, box.center)
            assert model.body(f"{kind}{i}").jntnum == 0  # static
    assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"obstacle{len(scene.obstacles)}") == -1
    cube = model.geom("object0")
    np.testing.assert_allclose(cube.size, [scene.object_half_size] * 3)
    assert cube.condim == 3
    np.testing.assert_allclose(model.body("object0").mass, scene.object_mass)
    assert model.jnt_type[model.joint("object0:joint").id] == mujoco.mjtJoint.mjJNT_FREE
    if scene.obstacles:
        assert not np.allclose(model.geom("obstacle0").rgba, model.geom("table0").rgba)
    slices = sensor_slices(model)
    assert sum(s.stop - s.start for s in slices.values()) == model.nsensordata
    assert {"grip_pos", "object_pos", "gripper_link_pos", "finger_qpos"} <= set(slices)


# ------------------------------------------------------------------------------------------------ physics

def test_block_cannot_pass_through_labyrinth_wall():
    """Push the block hard (-y at full action for 80 steps) into the wall at y = 0.75; it must stop at the wall.

    The same push without the walls carries the block past y = 0.75, so the test measures the wall.
    """
    wall = FETCH_PUSH_LABYRINTH.obstacles[0]
    assert wall.center[1] == 0.75
    limit = wall.center[1] + wall.half_size[1] + FETCH_PUSH_LABYRINTH.object_half_size  # 0.795

    def push(scene) -> np.ndarray:
        batch = FetchBatch(scene, 1, nthread=1)
        batch.reset(seed=0)
        obs = batch.set_object_positions(np.array([[1.20, 0.86, 0.425]]))
        obs = drive_to(batch, obs, np.array([1.20, 0.93, 0.50]), 10)  # behind the block (larger y), above it
        obs = drive_to(batch, obs, np.array([1.20, 0.93, 0.43]), 10)  # down to the block's height
        path = []
        for _ in range(80):
            obs = batch.step(np.array([[0.0, -1.0, -0.1, 0.0]])).observation
            path.append(obs["achieved_goal"][0])
        return np.array(path)

    path = push(FETCH_PUSH_LABYRINTH)
    assert path[:, 1].min() > limit - 0.002, f"block centre reached y = {path[:, 1].min():.4f} < {limit} - 2 mm"
    assert path[-1, 1] < limit + 0.01, f"the block never reached the wall (y = {path[-1, 1]:.4f})"
    assert np.all(np.abs(path[:, 0] - 1.20) < 0.05) and np.all(path[:, 2] < 0.45), "the block left the wall's face"
    free = push(FETCH_PUSH_LABYRINTH.replace(obstacles=()))
    assert free[:, 1].min() < wall.center[1], "without walls the same push should carry the block past y = 0.75"


@pytest.mark.parametrize("x_offset", [0.0, 0.025])
def test_blocked_gripper_cannot_pinch_and_lift_the_block(x_offset):
    """Press the closed gripper down over the block, then rise: the block must stay on the table.

    With only a closed-position command, the block pried the fingers open and was carried over the walls
    (a policy learned it); Gymnasium's block_gripper puts the fingers back to 0 after every step.
    """
    batch = FetchBatch(FETCH_PUSH_LABYRINTH, 1, nthread=1)
    batch.reset(seed=0)
    obs = batch.set_object_positions(np.array([[1.20, 0.90, 0.425]]))
    obs = drive_to(batch, obs, np.array([1.20 - x_offset, 0.90, 0.50]), 10)  # above the block
    heights, fingers = [], []
    for action in [[0.0, 0.0, -1.0, 1.0]] * 15 + [[0.0, 0.0, 1.0, 1.0]] * 15:  # press down, then rise
        obs = batch.step(np.array([action])).observation
        heights.append(obs["achieved_goal"][0, 2])
        fingers.append(obs["observation"][0, 9:11])
    assert max(heights) < 0.44, f"the block was lifted to z = {max(heights):.3f}"
    np.testing.assert_allclose(fingers, 0.0, atol=1e-9)


def test_scripted_push_solves_most_fetch_push_seeds():
    batch = FetchBatch(SCENES["FetchPush"], 10)
    obs = batch.reset(seed=list(range(10)))
    for _ in range(SCENES["FetchPush"].max_episode_steps):
        result = batch.step(push_policy(obs["observation"], obs["desired_goal"]))
        obs = result.observation
    distance = np.linalg.norm(obs["achieved_goal"] - obs["desired_goal"], axis=1)
    assert result.success.sum() >= 7, f"successes {result.success.sum()}/10, final distances {distance.round(3)}"
    np.testing.assert_array_equal(result.success, distance < 0.05)
    # The block moved (rotations included): the Euler angles equal Gymnasium's mat2euler of the site frame.
    from gymnasium_robotics.utils import rotations
    for i in range(batch.num_envs):
        data = batch.get_data(i)
        mujoco.mj_forward(batch.model, data)
        xmat = data.site_xmat[batch.model.site(OBJECT_SITE).id].reshape(3, 3)
        np.testing.assert_allclose(obs["observation"][i, 11:14], rotations.mat2euler(xmat), rtol=0, atol=1e-12)


# ------------------------------------------------------------------------------------------------ batching

@pytest.mark.parametrize("name", ["FetchPushLabyrinth", "FetchPickAndPlace"])
def test_batch_equals_single_envs_exactly(name):
    """N envs in one batch (2 threads) and N batches of one give bit-identical trajectories, subset resets included."""
    n, steps = 4, 24
    rng = np.random.default_rng(5)
    actions = rng.uniform(-1.2, 1.2, size=(steps, n, 4))  # beyond [-1, 1]: clipping included
    batch = FetchBatch(SCENES[name], n, nthread=2)
    singles = [FetchBatch(SCENES[name], 1, nthread=1) for _ in range(n)]

    def compare(obs_batch: dict, obs_singles: list[dict], step: int, what: str) -> None:
        for key in obs_batch:
            stacked = np.concatenate([o[key] for o in obs_singles])
            np.testing.assert_array_equal(obs_batch[key], stacked, err_msg=f"{what} {key}, step {step}")

    # An int seed s gives env i default_rng([s, i]); a single env gets the same with seed=[[s, i]].
    compare(batch.reset(seed=7), [s.reset(seed=[[7, i]]) for i, s in enumerate(singles)], -1, "reset")
    for t in range(steps):
        if t == steps // 2:  # subset reset with one seed per reset env
            obs_batch = batch.reset(seed=[11, 13], env_ids=[3, 1])
            singles[3].reset(seed=[11])
            singles[1].reset(seed=[13])
            compare(obs_batch, [s.observe() for s in singles], t, "subset reset")
        result = batch.step(actions[t])
        results = [s.step(actions[t, i:i + 1]) for i, s in enumerate(singles)]
        compare(result.observation, [r.observation for r in results], t, "step")
        np.testing.assert_array_equal(result.reward, np.concatenate([r.reward for r in results]),
                                      err_msg=f"reward, step {t}")
        np.testing.assert_array_equal(batch.get_states(), np.concatenate([s.get_states() for s in singles]),
                                      err_msg=f"state rows, step {t}")


def test_subset_reset_leaves_other_envs_untouched():
    batch = FetchBatch(SCENES["FetchPickObstacle"], 3)
    batch.reset(seed=1)
    for _ in range(5):
        batch.step(np.tile([0.3, -0.5, 0.2, 0.8], (3, 1)))
    states, goals, obs = batch.get_states(), batch.goals, batch.observe()
    rng_state = batch.rngs[0].bit_generator.state
    new = batch.reset(seed=[99], env_ids=[1])
    after = batch.get_states()
    np.testing.assert_array_equal(after[[0, 2]], states[[0, 2]])
    np.testing.assert_array_equal(batch.goals[[0, 2]], goals[[0, 2]])
    for key in obs:
        np.testing.assert_array_equal(new[key][[0, 2]], obs[key][[0, 2]])
    assert batch.rngs[0].bit_generator.state == rng_state
    assert not np.array_equal(after[1], states[1])
    # The reset env is back at the start: gripper at gripper_start, object at rest on the table.
    np.testing.assert_allclose(new["observation"][1, 0:3], SCENES["FetchPickObstacle"].gripper_start, atol=2e-3)
    assert batch.scene.object_start.contains(new["achieved_goal"][1], margin=1e-6)
    np.testing.assert_allclose(new["observation"][1, 14:25], 0.0, atol=1e-3)


def test_reset_seeding_is_reproducible_and_draws_from_the_scene():
    scene = SCENES["FetchPush"]
    a, b = FetchBatch(scene, 8, nthread=1), FetchBatch(scene, 8, nthread=1)
    first, again = a.reset(seed=3), b.reset(seed=3)
    for key in first:
        np.testing.assert_array_equal(first[key], again[key])
    assert len({tuple(g) for g in first["desired_goal"]}) == 8  # every env draws its own goal
    for i in range(8):  # env i: default_rng([3, i]) draws the object start (with rejection), then the goal
        rng = np.random.default_rng([3, i])
        start = scene.object_start.sample(rng, 1)[0]
        while np.linalg.norm(start[:2] - np.array(scene.gripper_start[:2])) < scene.object_min_gripper_distance:
            start = scene.object_start.sample(rng, 1)[0]
        np.testing.assert_allclose(first["achieved_goal"][i], start, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(first["desired_goal"][i], scene.goal.sample(rng, 1)[0])
    np.testing.assert_array_equal(a.reset()["desired_goal"], b.reset()["desired_goal"])  # seed=None continues
    assert not np.array_equal(a.reset(seed=4)["desired_goal"], first["desired_goal"])
    for _ in range(20):
        obs = a.reset()
        xy = obs["achieved_goal"][:, :2]
        assert np.all(np.linalg.norm(xy - np.array(scene.gripper_start[:2]), axis=1)
                      >= scene.object_min_gripper_distance)
        assert np.all(scene.object_start.contains(obs["achieved_goal"], margin=1e-9))
        assert np.all(scene.goal.region().contains(obs["desired_goal"], margin=1e-9))
        np.testing.assert_allclose(obs["observation"][:, 11:14], 0.0, atol=1e-12)  # identity orientation


# ------------------------------------------------------------------------------------------------ observation

def test_observation_layout_and_goals():
    batch = FetchBatch(SCENES["FetchPickAndPlace"], 3)
    obs = batch.reset(seed=0)
    for _ in range(3):
        obs = batch.step(np.tile([0.5, -0.3, -0.6, 1.0], (3, 1))).observation
    o = obs["observation"]
    assert o.shape == (3, 25) and o.dtype == np.float64
    assert obs["achieved_goal"].shape == obs["desired_goal"].shape == (3, 3)
    np.testing.assert_array_equal(o[:, 3:6], obs["achieved_goal"])
    np.testing.assert_array_equal(o[:, 6:9], o[:, 3:6] - o[:, 0:3])
    np.testing.assert_array_equal(obs["desired_goal"], batch.goals)
    # Against MuJoCo's own state of env 1: positions, finger joints, and velocities times the 0.04 s step.
    model, data = batch.model, batch.get_data(1)
    mujoco.mj_forward(model, data)
    np.testing.assert_allclose(o[1, 0:3], data.site_xpos[model.site(GRIP_SITE).id], atol=1e-12)
    np.testing.assert_allclose(o[1, 3:6], data.site_xpos[model.site(OBJECT_SITE).id], atol=1e-12)
    fingers = [model.jnt_qposadr[model.joint(j).id] for j in ("robot0:r_gripper_finger_joint",
                                                            "robot0:l_gripper_finger_joint")]
    np.testing.assert_allclose(o[1, 9:11], data.qpos[fingers], atol=1e-12)
    np.testing.assert_allclose(o[1, 23:25], data.qvel[[model.jnt_dofadr[model.joint(j).id] for j in (
        "robot0:r_gripper_finger_joint", "robot0:l_gripper_finger_joint")]] * STEP_TIME, atol=1e-12)
    grip_vel, obj_vel = site_velocity(model, data, GRIP_SITE), site_velocity(model, data, OBJECT_SITE)
    assert np.abs(grip_vel[3:]).max() > 0.05  # the gripper is moving
    np.testing.assert_allclose(o[1, 20:23], grip_vel[3:] * STEP_TIME, atol=1e-12)
    np.testing.assert_allclose(o[1, 14:17], obj_vel[3:] * STEP_TIME - grip_vel[3:] * STEP_TIME, atol=1e-12)
    np.testing.assert_allclose(o[1, 17:20], obj_vel[:3] * STEP_TIME, atol=1e-12)
    # set_goals overrides the desired goals (all, then a subset); reward and success follow them.
    batch.set_goals(obs["achieved_goal"])
    result = batch.step(np.zeros((3, 4)))
    np.testing.assert_array_equal(result.observation["desired_goal"], obs["achieved_goal"])
    batch.set_goals(np.array([[0.0, 0.0, 0.0]]), env_ids=[2])
    result = batch.step(np.zeros((3, 4)))
    assert result.success.tolist() == [True, True, False] and result.reward.tolist() == [0.0, 0.0, -1.0]
    assert result.reward.dtype == np.float32 and result.success.dtype == bool


def test_velocities_match_finite_differences_of_positions():
    """obs velocities are m/s x 0.04 s: a freely falling cube's obs velocity equals the central difference of its
    positions (m per env step) to within the integrator's O(g h^2) term; the gripper's too, within its
    in-step speed variation (mocap re-targeted every step). Unscaled velocities would be 25 times larger."""
    batch = FetchBatch(SCENES["FetchPickAndPlace"], 1, nthread=1)
    batch.reset(seed=0)
    obs = batch.set_object_positions(np.array([[1.45, 0.95, 0.90]]))  # away from the gripper, 0.5 m up
    observations = [obs["observation"][0]]
    for _ in range(6):
        observations.append(batch.step(np.array([[0.0, 1.0, 0.0, 0.0]])).observation["observation"][0])
    o = np.array(observations)  # [7, 25]
    object_vel = o[:, 14:17] + o[:, 20:23]  # (object - gripper) + gripper
    central = (o[2:, 3:6] - o[:-2, 3:6]) / 2  # m per env step, at steps 1..5
    np.testing.assert_allclose(object_vel[1:-1], central, atol=1e-3)
    assert object_vel[-2, 2] < -0.05  # falling ~0.2 m/step by then: the check is not vacuous
    np.testing.assert_allclose(o[:, 17:20], 0.0, atol=1e-9)  # no spin while falling
    grip_central = (o[2:, 0:3] - o[:-2, 0:3]) / 2
    ratio = o[1:-1, 21] / grip_central[:, 1]
    assert np.all((ratio > 0.5) & (ratio < 1.5)), ratio


def test_gripper_moves_by_action_times_scale():
    """The mocap goes to the gripper_link pose + 0.05 * action each step; in free space the gripper follows at a
    steady ~0.033 m per step at full action (the weld's lag), along the commanded axis only."""
    directions = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1]], float)
    batch = FetchBatch(SCENES["FetchPickAndPlace"], len(directions))
    obs = batch.reset(seed=0)
    actions = np.concatenate([directions, np.zeros((len(directions), 1))], axis=1)
    positions = [obs["observation"][:, 0:3]]
    for step in range(5):
        body = batch.get_data(0).xpos[batch.model.body("robot0:gripper_link").id].copy()
        positions.append(batch.step(actions * (1.0 if step else 0.5)).observation["observation"][:, 0:3])
        mocap = batch.get_data(0).mocap_pos[0]
        np.testing.assert_allclose(mocap - body, directions[0] * 0.05 * (1.0 if step else 0.5), atol=1e-12)
    moves = np.diff(np.array(positions), axis=0)  # [5, envs, 3]
    along = np.einsum("tek,ek->te", moves, directions)
    assert np.all((along[1:] > 0.6 * 0.05) & (along[1:] < 0.05)), along
    assert np.all(np.abs(moves - along[..., None] * directions).max(axis=-1)[1:] < 0.003)
    assert np.all(along[0] < along[1])  # half action, smaller move


def test_the_mujoco2_weld_holds_the_gripper_orientation_stiffly_and_changes_only_the_weld_rows():
    """MuJoCo 3.0 on regularises the weld's rotation rows with the gripper's rotational inverse weight (16 x the
    translational); MuJoCo 2.x, the authors' simulator, used the translational one on all six rows."""
    rng = np.random.default_rng(0)
    actions = np.concatenate([np.tile([0.0, 0.0, -1.0, 1.0], (6, 1)), rng.uniform(-1, 1, (60, 4))])[:, None]
    tilt, weld_d, states = {}, {}, {}
    for weld in GripperWeld:
        batch = FetchBatch(SCENES["FetchPickNoObstacle"].replace(gripper_weld=weld), 1, nthread=1)
        batch.reset(seed=3)
        gripper = batch.model.body(GRIPPER_BODY).id
        start = batch.get_data(0).xquat[gripper].copy()
        angles = []
        for action in actions:
            batch.step(action)
            angles.append(np.degrees(2 * np.arccos(min(1.0, abs(start @ batch.get_data(0).xquat[gripper])))))
        data = batch.get_data(0)
        rows = data.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        tilt[weld], weld_d[weld], states[weld] = max(angles), data.efc_D[rows], batch.get_states()[0]
    assert len(weld_d[GripperWeld.MUJOCO2]) == 6
    np.testing.assert_allclose(weld_d[GripperWeld.MUJOCO2], weld_d[GripperWeld.MUJOCO2][0])  # one weight, all rows
    assert weld_d[GripperWeld.MUJOCO3][3:].max() < weld_d[GripperWeld.MUJOCO3][:3].min() / 10
    np.testing.assert_allclose(weld_d[GripperWeld.MUJOCO3][:3], weld_d[GripperWeld.MUJOCO2][:3])
    assert tilt[GripperWeld.MUJOCO2] < 2.5 and tilt[GripperWeld.MUJOCO3] > 3 * tilt[GripperWeld.MUJOCO2], tilt
    # The same state (with contacts) under both models: every row but the weld's is regularised alike.
    regularisers = []
    for weld in GripperWeld:
        model = build_model(SCENES["FetchPickNoObstacle"].replace(gripper_weld=weld))
        data = mujoco.MjData(model)
        mujoco.mj_setState(model, data, states[GripperWeld.MUJOCO3], mujoco.mjtState.mjSTATE_INTEGRATION)
        mujoco.mj_forward(model, data)
        assert data.ncon > 0  # the block on the table at least
        regularisers.append((data.efc_type.copy(), data.efc_D.copy()))
    (types, d3), (_, d2) = regularisers
    others = types != mujoco.mjtConstraint.mjCNSTR_EQUALITY
    np.testing.assert_array_equal(d3[others], d2[others])


def test_without_arm_joint_limits_the_torso_stays_at_its_start_and_the_fingers_keep_theirs():
    """The torso starts at 0, below its range (0.0386 m): with limits, the limit lifts it during an episode; with
    none (the authors' robot.xml under MuJoCo 2.0) its damping holds it there."""
    torso_rise = {}
    for limits in (True, False):
        batch = FetchBatch(SCENES["FetchPickNoObstacle"].replace(arm_joint_limits=limits), 1, nthread=1)
        model = batch.model
        limited = {model.joint(j).name: bool(model.jnt_limited[j]) for j in range(model.njnt)}
        assert limited["robot0:r_gripper_finger_joint"] and limited["robot0:l_gripper_finger_joint"]
        assert limited["robot0:shoulder_lift_joint"] is limits and limited["robot0:elbow_flex_joint"] is limits
        batch.reset(seed=0)
        torso = model.joint("robot0:torso_lift_joint").qposadr[0]
        start = batch.get_data(0).qpos[torso]
        for _ in range(50):
            batch.step(np.zeros((1, 4)))
        torso_rise[limits] = batch.get_data(0).qpos[torso] - start
    assert torso_rise[True] > 0.004 and abs(torso_rise[False]) < 1e-4, torso_rise


def test_the_fingers_start_where_the_scene_says_and_a_zero_command_keeps_them_there():
    """finger_start = (0, 0.0271): every reset starts with the left finger open, as the authors' setup leaves it;
    the observation's finger entries (9:11, right then left) show it, and ctrl = qpos + 0 holds it."""
    scene = SCENES["FetchPickNoObstacle"]
    # The authors' start.
    assert scene.physics.finger_start == SCENES["FetchPickObstacle"].physics.finger_start == (0.0, 0.0271)
    assert SCENES["FetchPickAndThrow"].physics.finger_start is None
    batch = FetchBatch(scene, 2, nthread=1)
    far = np.array([[1.45, 0.80, OBJECT_REST_Z]] * 2)  # the cube clear of the fingers
    for seed in (0, 1):
        observation = batch.reset(seed=[seed, seed + 10], object_positions=far)
        np.testing.assert_allclose(observation["observation"][:, 9:11], [[0.0, 0.0271]] * 2, atol=1e-9)
        for _ in range(5):
            observation = batch.step(np.zeros((2, 4))).observation
        np.testing.assert_allclose(observation["observation"][:, 9:11], [[0.0, 0.0271]] * 2, atol=1e-3)
    closed = FetchBatch(scene.replace(finger_start=None), 1, nthread=1).reset(seed=0, object_positions=far[:1])
    np.testing.assert_allclose(closed["observation"][0, 9:11], [0.0, 0.0], atol=5e-4)


def _mujoco_py_step(model: mujoco.MjModel, data: mujoco.MjData, action: np.ndarray, substeps: int) -> None:
    """The authors' Fetch step under mujoco-py: mocap anchored on the gripper_link pose MjData holds, finger
    ctrl = qpos + command, then `substeps` mj_steps and no forward pass."""
    body = model.body(GRIPPER_BODY).id
    data.mocap_pos[0] = data.xpos[body] + 0.05 * action[:3]
    quat = data.xquat[body] + np.array([1.0, 0.0, 1.0, 0.0])
    data.mocap_quat[0] = quat / np.linalg.norm(quat)
    fingers = [model.jnt_qposadr[model.actuator_trnid[i, 0]] for i in range(model.nu)]
    data.ctrl[:] = data.qpos[fingers] + action[3]
    mujoco.mj_step(model, data, nstep=substeps)


def test_without_a_forward_pass_after_each_step_positions_are_seen_as_mujoco_py_left_them():
    """forward_after_step = false: the grip site, the object and the next mocap anchor one substep old, as in
    the authors' simulator (replayed here with plain mj_steps); the fingers' joint positions current."""
    scene = SCENES["FetchPickNoObstacle"].replace(forward_after_step=False)
    batch = FetchBatch(scene, 1, nthread=1)
    batch.reset(seed=2)
    model, data = batch.model, batch.get_data(0)
    grip, cube = model.site(GRIP_SITE).id, model.site(OBJECT_SITE).id
    fingers = [model.joint(f"robot0:{side}_gripper_finger_joint").qposadr[0] for side in "rl"]  # obs order
    rng = np.random.default_rng(0)
    lag = []
    for _ in range(15):  # the anchors' lag compounds: a mismatch would grow to millimetres
        action = rng.uniform(-1.0, 1.0, 4)
        obs = batch.step(action[None]).observation["observation"][0]
        _mujoco_py_step(model, data, action, scene.n_substeps)
        np.testing.assert_allclose(obs[0:3], data.site_xpos[grip], rtol=0, atol=1e-9)
        np.testing.assert_allclose(obs[3:6], data.site_xpos[cube], rtol=0, atol=1e-9)
        np.testing.assert_allclose(obs[9:11], data.qpos[fingers], rtol=0, atol=1e-9)
        current = mujoco.MjData(model)
        mujoco.mj_setState(model, current, batch.get_states()[0], mujoco.mjtState.mjSTATE_INTEGRATION)
        mujoco.mj_forward(model, current)
        lag.append(np.linalg.norm(current.site_xpos[grip] - obs[0:3]))
    assert max(lag) > 1e-4  # the gripper moves up to 2.5 mm in a substep: the lag is seen


def test_a_forward_pass_after_each_step_is_the_default_and_a_blocked_gripper_always_has_one():
    """Default: positions observed after the last substep. A blocked gripper's step ends with a forward pass
    (its fingers reset), so forward_after_step = false changes nothing there."""
    assert SCENES["FetchPickNoObstacle"].physics.forward_after_step is True
    observations = []
    for forward in (True, False):
        batch = FetchBatch(FETCH_PUSH_LABYRINTH.replace(forward_after_step=forward), 2, nthread=1)
        batch.reset(seed=1)
        rng = np.random.default_rng(1)
        observations.append([batch.step(rng.uniform(-1, 1, (2, 4))).observation["observation"] for _ in range(10)])
    np.testing.assert_array_equal(observations[0], observations[1])


@pytest.mark.parametrize("name", ["FetchPush", "FetchPickAndPlace"])
def test_blocked_gripper_keeps_fingers_closed(name):
    batch = FetchBatch(SCENES[name], 2)
    batch.reset(seed=0)
    for _ in range(10):
        obs = batch.step(np.array([[0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, -1.0]])).observation
    fingers = obs["observation"][:, 9:11]
    if SCENES[name].gripper is GripperMode.BLOCKED:
        np.testing.assert_allclose(fingers, 0.0, atol=1e-4)
    else:
        assert np.all(fingers[0] > 0.04) and np.all(fingers[1] < 1e-3), fingers  # open / closed on command


def test_engine_seconds_counts_only_the_time_inside_mujoco():
    """engine_seconds grows with every step, by less than the whole step call, and resets cost it nothing."""
    batch = FetchBatch(SCENES["FetchPush"], 4)
    batch.reset(seed=0)
    assert batch.engine_seconds == 0.0
    start = time.perf_counter()
    for _ in range(5):
        batch.step(np.zeros((4, 4)))
    total = time.perf_counter() - start
    after_steps = batch.engine_seconds
    assert 0.0 < after_steps < total
    batch.reset(seed=1)
    assert batch.engine_seconds == after_steps


def test_euler_from_axes_matches_gymnasium_robotics():
    from gymnasium_robotics.utils import rotations
    rng = np.random.default_rng(0)
    quats = rng.normal(size=(200, 4))
    quats[:3] = [[1, 0, 0, 0], [np.cos(np.pi / 4), 0, np.sin(np.pi / 4), 0], [0, 0, 1, 0]]  # incl. gimbal lock
    quats /= np.linalg.norm(quats, axis=1, keepdims=True)
    mats = np.array([rotations.quat2mat(q) for q in quats])  # [200, 3, 3]
    axes = mats.transpose(0, 2, 1).reshape(200, 9)  # columns x, y, z
    np.testing.assert_allclose(euler_from_axes(axes), rotations.mat2euler(mats), rtol=0, atol=1e-12)


# ------------------------------------------------------------------------------------------------ errors

def test_errors_name_the_argument_and_shapes():
    batch = FetchBatch(SCENES["FetchPush"], 2, nthread=1)
    with pytest.raises(RuntimeError, match="reset"):
        batch.step(np.zeros((2, 4)))
    batch.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions: expected shape \(2, 4\).*found \(4,\)"):
        batch.step(np.zeros(4))
    with pytest.raises(ValueError, match=r"env ids \[1\]"):
        batch.step(np.array([[0.0, 0, 0, 0], [np.nan, 0, 0, 0]]))
    with pytest.raises(ValueError, match=r"goals: expected shape \(1, 3\).*found \(2, 3\)"):
        batch.set_goals(np.zeros((2, 3)), env_ids=[0])
    with pytest.raises(ValueError, match=r"env_ids: indices must lie in \[0, 2\), found \[2\]"):
        batch.reset(env_ids=[2])
    with pytest.raises(ValueError, match="distinct"):
        batch.reset(env_ids=[1, 1])
    with pytest.raises(ValueError, match=r"seed: expected one seed per reset env \(2\), found 3"):
        batch.reset(seed=[1, 2, 3])
    with pytest.raises(ValueError, match="num_envs"):
        FetchBatch(SCENES["FetchPush"], 0)


def test_unstable_simulation_is_reported():
    batch = FetchBatch(SCENES["FetchPush"], 2, nthread=1)
    batch.reset(seed=0)
    batch.set_object_positions(np.array([[1e11, 0.0, 0.0]]), env_ids=[1])  # beyond MuJoCo's mjMAXVAL
    with pytest.warns(RuntimeWarning, match=r"envs \[1\]: \['mjWARN_BADQPOS'\]"):
        batch.step(np.zeros((2, 4)))


def test_the_lightest_cube_the_validation_accepts_is_the_lightest_mujocos_compiler_builds():
    from ghgg.envs.scenes.model import MUJOCO_MINVAL

    assert MUJOCO_MINVAL == mujoco.mjMINVAL
    push = SCENES["FetchPush"]
    for half_size in (0.025, 0.01):
        lightest = MUJOCO_MINVAL / (2.0 / 3.0 * half_size ** 2)  # the cube's inertia (2/3) m h² must exceed it
        build_model(push.replace(object_half_size=half_size, object_mass=lightest * 1.01))
        too_light = dataclasses.replace(push, object_half_size=half_size)  # validated
        object.__setattr__(too_light, "object_mass", lightest * 0.99)      # then changed behind validation's back
        with pytest.raises(ValueError, match="mass and inertia of moving bodies must be larger than mjMINVAL"):
            build_model(too_light)
        with pytest.raises(SceneError, match=r"^object_mass: .* too light for MuJoCo's compiler"):
            push.replace(object_half_size=half_size, object_mass=lightest * 0.99)
