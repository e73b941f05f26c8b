"""Build a MuJoCo model of a `Scene`: the Gymnasium-Robotics Fetch robot, tables, obstacles, object, goal marker.

The robot, its finger position actuators and the materials come from Gymnasium-Robotics'
``envs/assets/fetch/pick_and_place.xml`` (which includes ``shared.xml`` and ``robot.xml``; floor, robot, timestep
0.002, Newton solver, warmstart on). Its table is replaced by the scene's tables, its object is resized to the
scene's cube (free joint, condim 3, mass scene.object_mass, site ``object0``) and the scene's obstacles are added
as static boxes. The goal marker is the world site ``target0`` (moved to the goal only for rendering). Sensors are
appended so that a whole observation is a slice of ``MjData.sensordata``.

Differences from Gymnasium-Robotics' model, each explained where it is made:

- obstacles are rigid (stiff contact, `OBSTACLE_SOLREF` / `OBSTACLE_SOLIMP`); tables keep the default contact;
- the floor-base contact is excluded (the base is fixed by its damped slides; saves ~10 % of the physics time);
- the mocap weld's relative pose is identity, as Gymnasium's ``reset_mocap_welds`` sets it at run time;
- with ``scene.physics.arm_joint_limits`` False the arm's joints are unlimited, as MuJoCo 2.0 read the authors'
  robot.xml.

Sensor layout (``SENSORS``, in sensordata order; ``sensor_slices(model)`` gives the index ranges):

| name            | type         | object                       | dim | notes                               |
|-----------------|--------------|------------------------------|-----|-------------------------------------|
| grip_pos        | FRAMEPOS     | site robot0:grip             | 3   | m, world frame                      |
| grip_quat       | FRAMEQUAT    | site robot0:grip             | 4   | w, x, y, z                          |
| grip_linvel     | FRAMELINVEL  | site robot0:grip             | 3   | m/s, world frame                    |
| grip_angvel     | FRAMEANGVEL  | site robot0:grip             | 3   | rad/s, world frame                  |
| object_pos      | FRAMEPOS     | site object0                 | 3   |                                     |
| object_quat     | FRAMEQUAT    | site object0                 | 4   |                                     |
| object_linvel   | FRAMELINVEL  | site object0                 | 3   |                                     |
| object_angvel   | FRAMEANGVEL  | site object0                 | 3   |                                     |
| object_axes     | FRAMEX/Y/ZAXIS | site object0               | 9   | xmat columns x, y, z                |
| gripper_link_pos  | FRAMEPOS   | body frame robot0:gripper_link | 3 | the body the mocap is welded to     |
| gripper_link_quat | FRAMEQUAT  | body frame robot0:gripper_link | 4 |                                     |
| finger_qpos     | JOINTPOS     | r, then l finger joint       | 2   | m (model order, as Gymnasium)       |
| finger_qvel     | JOINTVEL     | r, then l finger joint       | 2   | m/s                                 |
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import mujoco
import numpy as np

from ghgg.envs.scenes import GripperWeld, Scene

OBSTACLE_RGBA = (0.80, 0.35, 0.15, 1.0)  # obstacles are orange-brown, tables stay Gymnasium's light grey
# Obstacles are rigid walls. With MuJoCo's default soft contact (solref 0.02, solimp 0.9 0.95) the mocap weld pushes
# the cube ~1.7 cm into a wall and tilts it up; with the stiffest stable time constant (2 x timestep) and an
# impedance near 1 the cube stops within 0.5 mm. priority 1 makes every contact with an obstacle use these values
# instead of mixing them with the other geom's.
OBSTACLE_SOLREF = (0.004, 1.0)
OBSTACLE_SOLIMP = (0.99, 0.999, 0.001, 0.5, 2.0)
OBSTACLE_PRIORITY = 1
GOAL_SITE = "target0"
OBJECT_SITE = "object0"
GRIP_SITE = "robot0:grip"
GRIPPER_BODY = "robot0:gripper_link"
MOCAP_BODY = "robot0:mocap"
FINGER_JOINTS = ("robot0:r_gripper_finger_joint", "robot0:l_gripper_finger_joint")

_S = mujoco.mjtSensor
_O = mujoco.mjtObj
# (name, [(sensor type, object type, object name), ...]); each entry's sensors are contiguous in sensordata.
SENSORS: tuple[tuple[str, tuple[tuple[int, int, str], ...]], ...] = (
    ("grip_pos", ((_S.mjSENS_FRAMEPOS, _O.mjOBJ_SITE, GRIP_SITE),)),
    ("grip_quat", ((_S.mjSENS_FRAMEQUAT, _O.mjOBJ_SITE, GRIP_SITE),)),
    ("grip_linvel", ((_S.mjSENS_FRAMELINVEL, _O.mjOBJ_SITE, GRIP_SITE),)),
    ("grip_angvel", ((_S.mjSENS_FRAMEANGVEL, _O.mjOBJ_SITE, GRIP_SITE),)),
    ("object_pos", ((_S.mjSENS_FRAMEPOS, _O.mjOBJ_SITE, OBJECT_SITE),)),
    ("object_quat", ((_S.mjSENS_FRAMEQUAT, _O.mjOBJ_SITE, OBJECT_SITE),)),
    ("object_linvel", ((_S.mjSENS_FRAMELINVEL, _O.mjOBJ_SITE, OBJECT_SITE),)),
    ("object_angvel", ((_S.mjSENS_FRAMEANGVEL, _O.mjOBJ_SITE, OBJECT_SITE),)),
    # The columns of the object site's xmat, so that the Euler angles match Gymnasium's mat2euler(site_xmat) exactly.
    ("object_axes", tuple((s, _O.mjOBJ_SITE, OBJECT_SITE)
                          for s in (_S.mjSENS_FRAMEXAXIS, _S.mjSENS_FRAMEYAXIS, _S.mjSENS_FRAMEZAXIS))),
    # mjOBJ_XBODY is the body frame (MjData.xpos / xquat); mjOBJ_BODY would be the inertial frame.
    ("gripper_link_pos", ((_S.mjSENS_FRAMEPOS, _O.mjOBJ_XBODY, GRIPPER_BODY),)),
    ("gripper_link_quat", ((_S.mjSENS_FRAMEQUAT, _O.mjOBJ_XBODY, GRIPPER_BODY),)),
    ("finger_qpos", tuple((_S.mjSENS_JOINTPOS, _O.mjOBJ_JOINT, j) for j in FINGER_JOINTS)),
    ("finger_qvel", tuple((_S.mjSENS_JOINTVEL, _O.mjOBJ_JOINT, j) for j in FINGER_JOINTS)),
)


def fetch_asset_dir() -> Path:
    """The folder of Gymnasium-Robotics' Fetch MJCF files (robot.xml, shared.xml, pick_and_place.xml)."""
    # find_spec, not import: importing gymnasium_robotics registers (and prints about) all of its envs.
    spec = importlib.util.find_spec("gymnasium_robotics")
    if spec is None or not spec.submodule_search_locations:
        raise ModuleNotFoundError("gymnasium_robotics is not installed; ghgg needs its Fetch assets (robot.xml, "
                                  "shared.xml, meshes): pip install gymnasium-robotics")
    return Path(spec.submodule_search_locations[0]) / "envs" / "assets" / "fetch"


def build_spec(scene: Scene) -> mujoco.MjSpec:
    """The editable MjSpec of `scene` (see the module docstring); `build_model` compiles it."""
    spec = mujoco.MjSpec.from_file(str(fetch_asset_dir() / "pick_and_place.xml"))
    spec.modelname = f"ghgg_{scene.name}"
    spec.option.timestep = scene.timestep
    world = spec.worldbody

    # The base stands on three slides damped at 1e11 N s/m (fixed in effect); its 4 floor contacts only add 16
    # constraint rows per substep (~10 % of the physics time) and hold nothing up that the damping does not.
    spec.add_exclude(bodyname1="world", bodyname2="robot0:base_link")
    if not scene.physics.arm_joint_limits:
        for joint in spec.joints:
            if joint.name.startswith("robot0:") and joint.name not in FINGER_JOINTS:
                joint.limited = mujoco.mjtLimited.mjLIMITED_FALSE

    spec.delete(spec.body("table0"))
    for i, table in enumerate(scene.tables):
        body = world.add_body(name=f"table{i}", pos=table.center)
        body.add_geom(name=f"table{i}", type=mujoco.mjtGeom.mjGEOM_BOX, size=table.half_size,
                      material="table_mat", mass=2000.0)
    for i, obstacle in enumerate(scene.obstacles):
        body = world.add_body(name=f"obstacle{i}", pos=obstacle.center)
        body.add_geom(name=f"obstacle{i}", type=mujoco.mjtGeom.mjGEOM_BOX, size=obstacle.half_size,
                      rgba=OBSTACLE_RGBA, mass=2000.0, solref=OBSTACLE_SOLREF, solimp=OBSTACLE_SOLIMP,
                      priority=OBSTACLE_PRIORITY)

    # The object: a free cube resting at the start centre (each reset moves it).
    obj = spec.body("object0")
    obj.pos = scene.object_start.center
    cube = spec.geom("object0")
    h = scene.object_half_size
    cube.size = (h, h, h)
    cube.mass = scene.object_mass
    cube.condim = 3

    # Goal marker: Gymnasium's target0 site, moved into the world body so its pos is the goal itself.
    spec.delete(spec.site(GOAL_SITE))
    world.add_site(name=GOAL_SITE, pos=scene.goal.region().center, size=(0.02, 0.02, 0.02),
                   rgba=(1, 0, 0, 1), type=mujoco.mjtGeom.mjGEOM_SPHERE)

    for name, entries in SENSORS:
        for k, (stype, otype, oname) in enumerate(entries):
            spec.add_sensor(name=f"ghgg:{name}:{k}", type=stype, objtype=otype, objname=oname)
    return spec


def build_model(scene: Scene) -> mujoco.MjModel:
    """Compile `scene` into an MjModel (timestep scene.timestep, warmstart on, Newton solver as in the assets).

    The mocap weld's relative pose is set to identity, as Gymnasium-Robotics' ``reset_mocap_welds`` does, so the
    gripper_link body frame follows the mocap pose exactly. With ``scene.physics.gripper_weld`` MUJOCO2 the weld
    holds the gripper's orientation as MuJoCo 2.x's did (`ghgg.envs.scenes.GripperWeld`).

    Args:
      scene: the task description.

    Returns:
      The compiled model; ``sensor_slices(model)`` locates the observation sensors.
    """
    model = build_spec(scene).compile()
    for i in range(model.neq):
        if model.eq_type[i] == mujoco.mjtEq.mjEQ_WELD:
            model.eq_data[i, :7] = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)
            if scene.physics.gripper_weld is GripperWeld.MUJOCO2:
                # MuJoCo 2.x regularised all six weld rows with the bodies' translational inverse weight (fixed in
                # 3.0, google-deepmind/mujoco#1483). The rotational weight enters only the constraint regulariser,
                # and no other row of the Fetch model reads these bodies' (tests/test_sim.py checks).
                for body in (model.eq_obj1id[i], model.eq_obj2id[i]):
                    model.body_invweight0[body, 1] = model.body_invweight0[body, 0]
    return model


def sensor_slices(model: mujoco.MjModel) -> dict[str, slice]:
    """Index ranges of each entry of `SENSORS` in ``MjData.sensordata`` (shape [nsensordata])."""
    out = {}
    for name, entries in SENSORS:
        first = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, f"ghgg:{name}:0")
        last = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, f"ghgg:{name}:{len(entries) - 1}")
        if first < 0 or last < 0:
            raise ValueError(f"model has no sensor ghgg:{name}:*; build it with ghgg.envs.sim.build_model")
        start = int(model.sensor_adr[first])
        stop = int(model.sensor_adr[last] + model.sensor_dim[last])
        out[name] = slice(start, stop)
    return out


def id_of(model: mujoco.MjModel, objtype: int, name: str) -> int:
    """mj_name2id that raises ValueError naming the missing object."""
    i = mujoco.mj_name2id(model, objtype, name)
    if i < 0:
        raise ValueError(f"model has no {mujoco.mjtObj(objtype).name[6:].lower()} named {name!r}")
    return int(i)


def finger_actuator_joint_qpos_adr(model: mujoco.MjModel) -> np.ndarray:
    """qpos address of the joint each actuator drives, shape [nu] (Gymnasium's ``ctrl = qpos + action``)."""
    return np.array([model.jnt_qposadr[model.actuator_trnid[i, 0]] for i in range(model.nu)], dtype=np.int64)
