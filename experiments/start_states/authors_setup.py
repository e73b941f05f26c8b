"""The authors' `_env_setup` replayed on our FetchPickNoObstacle model: where it leaves the gripper and its fingers.

Their setup (mbrucker07/gym@0e011cf, `pick_noobstacle.py`, the same in `pick_obstacle.py` and `pick_and_throw.py`)
sets the base slides, sends the mocap to the site `init_center` at table-top height (z = 0.40, where the
fingertips cannot go) and steps 10 + 1 env steps of 20 substeps with contacts on; that state is the start of every
episode (`initial_state`). Plain mujoco and numpy, no ghgg import, so it runs under old MuJoCo wheels too:

    python -m venv /tmp/mj237 && /tmp/mj237/bin/pip install mujoco==2.3.7 numpy
    /tmp/mj237/bin/python experiments/start_states/authors_setup.py     # results/start_states/authors_setup_2.3.7.json
    .venv/bin/python experiments/start_states/authors_setup.py          # this MuJoCo: authors_setup_4.1.0.json

The model is `results/pick_physics/mujoco_versions/FetchPickNoObstacle.xml`, ghgg's model written out as MJCF that
MuJoCo 2.3.7 parses (`results/pick_physics/mujoco_versions.md`); its robot, table and contacts are those of the
authors' files. Printed and written (into results/start_states/, or the folder --out names): per env step the grip
site and the two finger joints' openings, and at the end the robot's joint positions and velocities.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import mujoco
import numpy as np

RESULTS = Path(__file__).resolve().parents[2] / "results"
XML = RESULTS / "pick_physics" / "mujoco_versions" / "FetchPickNoObstacle.xml"
BASE_SLIDES = {"robot0:slide0": 0.405, "robot0:slide1": 0.48, "robot0:slide2": 0.0}
OBJECT_QPOS = (1.25, 0.53, 0.4, 1.0, 0.0, 0.0, 0.0)  # their initial_qpos of object0:joint
# init_center: the table body (1.3, 0.75, 0.2) plus the site's offset; (0, 0.2, 0.2) on the pick scenes with the
# block start at the table's far side, (0, 0, 0.2) on FetchPickAndThrow.
INIT_CENTERS = {"FetchPickNoObstacle, FetchPickObstacle": (1.3, 0.95, 0.4), "FetchPickAndThrow": (1.3, 0.75, 0.4)}
GRIPPER_ROTATION = np.array([1.0, 0.0, 1.0, 0.0]) / np.sqrt(2.0)
ENV_STEPS, SUBSTEPS = 11, 20  # 10 in the loop and one more at the end of _env_setup


def setup(model: mujoco.MjModel, init_center: tuple[float, float, float]) -> dict:
    data = mujoco.MjData(model)
    for name, value in BASE_SLIDES.items():
        data.qpos[model.jnt_qposadr[model.joint(name).id]] = value
    obj = model.jnt_qposadr[model.joint("object0:joint").id]
    data.qpos[obj:obj + 7] = OBJECT_QPOS
    mujoco.mj_forward(model, data)
    data.mocap_pos[0] = init_center
    data.mocap_quat[0] = GRIPPER_ROTATION
    finger = {side: model.jnt_qposadr[model.joint(f"robot0:{side}_gripper_finger_joint").id] for side in "rl"}
    steps = []
    for step in range(1, ENV_STEPS + 1):
        mujoco.mj_step(model, data, nstep=SUBSTEPS)
        steps.append({"step": step, "grip": data.site_xpos[model.site("robot0:grip").id].round(5).tolist(),
                      "finger_right": round(float(data.qpos[finger["r"]]), 5),
                      "finger_left": round(float(data.qpos[finger["l"]]), 5)})
    joints = {model.joint(j).name: {"qpos": round(float(data.qpos[model.jnt_qposadr[j]]), 5),
                                    "qvel": round(float(data.qvel[model.jnt_dofadr[j]]), 5)}
              for j in range(model.njnt) if model.joint(j).name.startswith("robot0:")}
    return {"init_center": list(init_center), "steps": steps, "joints": joints}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=RESULTS / "start_states",
                        help="the folder of authors_setup_<mujoco version>.json (default results/start_states)")
    args = parser.parse_args()
    model = mujoco.MjModel.from_xml_path(str(XML))
    result = {"mujoco": mujoco.__version__,
              "scenes": {name: setup(model, center) for name, center in INIT_CENTERS.items()}}
    args.out.mkdir(parents=True, exist_ok=True)
    out = args.out / f"authors_setup_{mujoco.__version__}.json"
    out.write_text(json.dumps(result, indent=1) + "\n")
    for name, scene in result["scenes"].items():
        last = scene["steps"][-1]
        print(f"mujoco {mujoco.__version__} {name}: grip {last['grip']}, fingers right {last['finger_right']} "
              f"left {last['finger_left']}")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
