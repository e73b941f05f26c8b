"""Scripted controllers for the Fetch scenes: physics checks and demonstrations, not learners.

Both take the observations [N, 25] and goals [N, 3] of N envs and return actions [N, 4], each env following its
own phase; `ghgg video --policy scripted` shows `Push` on the blocked-gripper scenes, `PickAndPlace` on the others.

`Push` lifts the closed gripper, moves behind the block as seen from the goal, lowers it and pushes in a
straight line. It knows nothing of obstacles: where a wall stands between the block and the goal
(FetchPushLabyrinth) it pushes the block into the wall. When the block slips off the pushing line it lifts and
starts again.

`PickAndPlace` moves the open gripper over the block, descends, closes, lifts to a carrying height, carries the
block over the obstacles to the goal (or as far towards it as the arm reaches), lowers it and, for a goal on a
surface, lets go: with this MuJoCo's weld the far row of bins of FetchPickAndThrow lies just beyond the reach, and
the block is dropped into them from the reach limit. A goal on a surface farther from the shoulder than the arm
reaches at any height, plus the success threshold, gets a throw instead. That is every bin of FetchPickAndThrow
under MuJoCo 2.x's stiff weld (`GripperWeld.MUJOCO2`, the scene's own). After the lift the gripper winds up in front of the
shoulder at 0.65 m, swings out and up at full speed towards the goal and opens the fingers a step after the grip
site passes THROW_LEAD short of the goal's x (or where the arm stalls). It is adapted from the throw that
`results/pick_physics/throw_reach.md` found best for the near row under MUJOCO2, and tuned for goals ahead of the
robot (+x), as FetchPickAndThrow's bins are: the wind-up point is fixed and the release depends on x alone.
Under MUJOCO2 no scripted throw reached the far row; this one drops the block short of it.

Each env follows its own phase (batched, no Python per env); actions are proportional to the position error
and saturate at 5 cm of error (a full action).
"""

from __future__ import annotations

import enum

import numpy as np

from ghgg.envs.scenes import SHOULDER_XY, Scene, gripper_reach, shoulder_distance

GAIN = 20.0  # action per metre of error: a full action (5 cm per step) at 5 cm of error
OPEN, CLOSED = 1.0, -1.0  # finger commands


class Phase(enum.IntEnum):
    RAISE = 0  # up from the start, fingers closed (they may start touching the block)
    ABOVE = 1  # over the block, fingers open
    DESCEND = 2  # grip site down to the block's centre
    CLOSE = 3  # fingers close for CLOSE_STEPS
    LIFT = 4  # straight up to the carrying height
    CARRY = 5  # over to the goal at the carrying height
    LOWER = 6  # down to the goal, still holding
    RELEASE = 7  # fingers open over a goal that lies on a surface (a goal in the air is held)
    WINDUP = 8  # after LIFT, for a goal beyond reach: to the swing start, still holding
    SWING = 9  # out and up at full speed towards the goal
    THROWN = 10  # fingers open; the gripper backs off, clear of the flying block


# The phase after each phase (after LIFT, WINDUP instead of CARRY for a throw); RELEASE and THROWN are last.
NEXT = np.array([Phase.ABOVE, Phase.DESCEND, Phase.CLOSE, Phase.LIFT, Phase.CARRY, Phase.LOWER, Phase.RELEASE,
                 Phase.RELEASE, Phase.SWING, Phase.THROWN, Phase.THROWN], dtype=np.int64)
CLOSE_STEPS = 6

# Adapted from the throw of results/pick_physics/throw_reach.md that filled the near bins of FetchPickAndThrow
# under the mujoco2 weld: the swing starts 43 cm in front of the shoulder (x 1.15), at 0.65 m (started at the
# goal's y instead, it missed every throw to the outer bins), and goes out and up at full speed. The fingers open
# one step after the grip site passes 30 cm short of the goal's x: at grip x 1.37-1.38 for the near bins (the
# block lands mid-bin, at 1.62-1.63), while the arm still moves fast. The release is knife-edged: with a lead of
# 0.2775 (opening a step later, the arm already slowing) 2 of 40 throws land, against 39 of 40. The swing goes on
# for a step while the fingers open.
WINDUP_X, THROW_Z, THROW_LEAD, FOLLOW_STEPS = 0.43, 0.65, 0.30, 1


class Push:
    """Push the block to the goal in a straight line with the closed gripper (blocked-gripper scenes).

    Args:
      scene: the scene (its action scale and cube size).
      num_envs: N.
    """

    def __init__(self, scene: Scene, num_envs: int):
        self.scene = scene
        self.phase = ["lift"] * num_envs

    def __call__(self, obs: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """obs [N, 25], goal [N, 3] -> actions [N, 4]; advances each env's phase."""
        return np.stack([self._act(k, obs[k, 0:3], obs[k, 3:6], goal[k]) for k in range(len(obs))])

    def _act(self, k: int, grip: np.ndarray, block: np.ndarray, goal: np.ndarray) -> np.ndarray:
        scene, half = self.scene, self.scene.object_half_size
        offset = goal[:2] - block[:2]
        distance = float(np.linalg.norm(offset))
        if distance < scene.distance_threshold / 2:
            return np.zeros(4)  # there: hold still
        direction = offset / distance
        behind = block[:2] - direction * (half + 0.02)  # gripper centre 2 cm behind the block's back face
        low, high = block[2], block[2] + 0.08
        relative = grip[:2] - block[:2]
        along = float(relative @ direction)
        lateral = float(np.linalg.norm(relative - along * direction))
        phase = self.phase[k]
        if phase == "push" and not (along < -half and lateral < half and grip[2] < low + 0.02):
            phase = "lift"  # the block slipped sideways: go round again
        if phase == "lift":
            target = np.array([*grip[:2], high])
            if grip[2] > high - 0.01:
                phase = "over"
        if phase == "over":
            target = np.array([*behind, high])
            if np.linalg.norm(grip[:2] - behind) < 0.01:
                phase = "lower"
        if phase == "lower":
            target = np.array([*behind, low])
            if grip[2] < low + 0.01:
                phase = "push"
        if phase == "push":
            # Track the line through the block to the goal, at most 3 cm ahead, slower near the goal.
            target = np.array([*(behind + direction * min(distance, 0.03)), low])
        self.phase[k] = phase
        return np.append(np.clip((target - grip) / scene.action_scale, -1.0, 1.0), CLOSED)


class PickAndPlace:
    """Pick the block and place it at the goal, over every obstacle; throw it where the goal lies beyond reach.

    Args:
      scene: the scene (its obstacles set the carrying height: 5 cm of clearance above the highest one; its
        gripper weld and success threshold decide which goals need a throw).
      num_envs: N.
    """

    def __init__(self, scene: Scene, num_envs: int):
        tops = [box.high[2] for box in scene.obstacles] + [box.high[2] for box in scene.tables]
        self.carry_z = max(tops) + scene.object_half_size + 0.05
        self.rest_z = max(box.high[2] for box in scene.tables) + scene.object_half_size
        # Beyond reach as ghgg.envs.checks decides it (distance from the shoulder axis > reach + threshold), but
        # at the best height, not the goal's: a block let go over a goal on a surface may be held at any height.
        # With this MuJoCo's weld that leaves the far bins of FetchPickAndThrow (8-11 cm beyond the reach at their
        # height) to the carry, whose drop from the reach limit fills them; the throw was tuned for MUJOCO2.
        best_reach = max(gripper_reach(z, scene.physics.gripper_weld) for z in np.linspace(self.rest_z, 1.4, 100))
        self.throw_beyond = best_reach + scene.distance_threshold
        self.windup = np.array([SHOULDER_XY[0] + WINDUP_X, SHOULDER_XY[1], THROW_Z])
        self.phase = np.full(num_envs, Phase.RAISE, dtype=np.int64)
        self.timer = np.zeros(num_envs, dtype=np.int64)  # steps in the current phase
        self.previous_grip = np.full((num_envs, 3), np.nan)

    def __call__(self, obs: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """obs [N, 25], goal [N, 3] -> actions [N, 4]; advances each env's phase."""
        grip, block = obs[:, 0:3], obs[:, 3:6]
        phase = self.phase
        target = grip.copy()
        fingers = np.full(len(grip), OPEN)

        raise_ = phase == Phase.RAISE
        target[raise_, 2] = block[raise_, 2] + 0.08
        above = phase == Phase.ABOVE
        target[above, :2], target[above, 2] = block[above, :2], block[above, 2] + 0.08
        descend = phase == Phase.DESCEND
        target[descend] = block[descend]
        close = phase == Phase.CLOSE
        target[close] = block[close]
        # Closed while rising: the fingers start at the block, and opening them there flicks it away.
        holding = (phase >= Phase.CLOSE) & (phase != Phase.RELEASE) & (phase != Phase.THROWN)
        fingers[holding | raise_] = CLOSED
        lift = phase == Phase.LIFT
        target[lift, 2] = self.carry_z
        carry = phase == Phase.CARRY
        target[carry, :2], target[carry, 2] = goal[carry, :2], self.carry_z
        lower = (phase == Phase.LOWER) | (phase == Phase.RELEASE)
        target[lower] = goal[lower]
        target[lower, 2] = np.maximum(goal[lower, 2], self.rest_z)
        windup = phase == Phase.WINDUP
        target[windup] = self.windup
        # A target a full action (5 cm) ahead on the largest axis: full speed towards the goal in x-y, and up.
        swing = np.concatenate([goal[:, :2] - grip[:, :2], np.zeros((len(grip), 1))], axis=1)
        swing /= np.maximum(np.abs(swing).max(axis=1, keepdims=True), 1e-9)
        swing[:, 2] = 1.0
        swinging = (phase == Phase.SWING) | ((phase == Phase.THROWN) & (self.timer < FOLLOW_STEPS))
        target[swinging] = grip[swinging] + swing[swinging] / GAIN
        back_off = (phase == Phase.THROWN) & (self.timer >= FOLLOW_STEPS)
        target[back_off] = grip[back_off] + np.array([-0.5, 0.0, 0.5]) / GAIN

        error = target - grip
        near_xy = np.linalg.norm(error[:, :2], axis=1) < 0.01
        near_z = np.abs(error[:, 2]) < 0.01
        moved = np.linalg.norm(grip - self.previous_grip, axis=1)
        # The arm's reach ends before the far bins of FetchPickAndThrow: stopped there counts as arrived.
        stalled = moved < 0.002
        self.previous_grip = grip.copy()
        on_surface = goal[:, 2] <= self.rest_z
        throw = on_surface & (shoulder_distance(goal) > self.throw_beyond)
        # The swing starts from rest: at the swing start, or where the arm stops short of it (it does under
        # MUJOCO2 from some grasps). A stall counts only after a few steps: the arm starts each move slowly.
        stopped = stalled & (self.timer >= 3)
        let_go = (grip[:, 0] >= goal[:, 0] - THROW_LEAD) | stopped
        advance = ((raise_ & near_z) | (above & near_xy) | (descend & near_xy & near_z)
                   | (close & (self.timer >= CLOSE_STEPS - 1)) | (lift & near_z) | (carry & (near_xy | stalled))
                   | ((phase == Phase.LOWER) & ((near_xy & near_z) | stalled) & on_surface)
                   | (windup & stopped) | ((phase == Phase.SWING) & let_go))
        following = np.where(lift & throw, Phase.WINDUP, NEXT[phase])
        self.phase = np.where(advance, following, phase)
        self.timer = np.where(advance, 0, self.timer + 1)

        action = np.empty((len(grip), 4))
        action[:, :3] = np.clip(error * GAIN, -1.0, 1.0)
        action[:, 3] = fingers
        return action

