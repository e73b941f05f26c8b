"""The Fetch arm's reach, measured per gripper weld: how far from the shoulder the grip site gets at each height."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ghgg.envs.scenes.model import GripperWeld

# The Fetch arm's reach: the farthest horizontal distance from the shoulder's pan axis (at SHOULDER_XY; the robot
# base stands where `ghgg.envs.sim.batch.INITIAL_QPOS` puts it in every scene) that the grip site gets to when driven
# straight outwards at height z along the robot's x axis for 150 env steps (a P-controller on the grip site, as in
# tests/test_user_scenes.py; 0.4 and 0.8 rad to the side it gets up to 2.5 cm farther, hence REACH_TOLERANCE).
# It depends on the weld. This MuJoCo's (mujoco 4.0.1; 4.1.0 agrees to 1 mm) lets the gripper tip over near the
# limit, by 48° at the lowest height and 64° at 0.79 m, more above: it is the reach of a tipped gripper, and the
# grip lags its target by up to 5 cm there (it follows within 1 cm out to about 0.9 m). MuJoCo 2.x's weld
# (`GripperWeld.MUJOCO2`, measured under mujoco 4.1.0) keeps the gripper within 7° of upright, and the reach is
# 0.2 m shorter at the table, 0.4 m at z = 0.93. Its first row was measured at z = 0.418: the fingers rest on the
# table there. Driven outwards the grip rises no higher than the last row (1.344 m; 0.9664 m with the mujoco2
# weld, tabulated at 0.967); nearer the robot it gets higher, so a start above it is refused where the arm could
# get there.
SHOULDER_XY = (0.7245, 0.7441)
_REACH_Z = (0.413, 0.460, 0.507, 0.554, 0.601, 0.649, 0.696, 0.743, 0.790, 0.838, 0.885,
            0.932, 0.979, 1.026, 1.073, 1.120, 1.166, 1.213, 1.259, 1.304, 1.344)
_REACH = {  # weld: (heights z, reach at each)
    "mujoco3": (_REACH_Z, (1.012, 1.028, 1.040, 1.051, 1.059, 1.066, 1.070, 1.071, 1.071, 1.069, 1.065,
                                     1.059, 1.051, 1.041, 1.029, 1.015, 0.999, 0.981, 0.961, 0.939, 0.918)),
    "mujoco2": (_REACH_Z[:12] + (0.967,), (0.821, 0.824, 0.824, 0.821, 0.814, 0.805, 0.792, 0.776, 0.756,
                                                     0.732, 0.704, 0.671, 0.646)),
}
REACH_TOLERANCE = 0.03  # m: how far beyond the tabulated reach a gripper or object start may lie before refusal



def gripper_reach(z: float, weld: GripperWeld | str = "mujoco3") -> float:
    """How far (m, horizontally from the shoulder axis at `SHOULDER_XY`) the grip site reaches at height z.

    Interpolated in the table measured with that gripper weld: 0 above its top height, the lowest
    measured height's value below it. The mujoco2 weld's reach is about 0.2 m shorter (the gripper does not tip).
    """
    heights, reach = _REACH[getattr(weld, "value", weld)]
    return float(np.interp(z, heights, reach, right=0.0))


def highest_reach(weld: GripperWeld | str = "mujoco3") -> float:
    """The highest tabulated height (m) of that weld's reach; the grip site driven outwards rises no higher."""
    return _REACH[getattr(weld, "value", weld)][0][-1]


def weld_words(weld: GripperWeld | str) -> str:
    """' with the mujoco2 gripper weld' where the reach is the non-default weld's, else ''."""
    name = getattr(weld, "value", weld)
    return "" if name == "mujoco3" else f" with the {name} gripper weld"


def shoulder_distance(points: np.ndarray) -> np.ndarray:
    """Horizontal distance (m) of points [..., 3] from the shoulder's pan axis: [...]."""
    return np.linalg.norm(np.asarray(points, float)[..., :2] - np.asarray(SHOULDER_XY), axis=-1)
