"""ghgg side of the MuJoCo-version comparison (mujoco 4.1, the project venv): see mujoco_versions.md.

Modes:
  export      write mujoco_versions/FetchPickNoObstacle.xml (our FetchPickNoObstacle model as MJCF that mujoco 2.3.7
              parses; checked to compile under 4.1 to exactly the arrays of ghgg.envs.sim.build_model) and
              mujoco_versions/resets.npz (the MjData state of FetchBatch resets with seeds 0..N-1).
  crosscheck  replay the open-loop action sets of mujoco_versions/actions.npz in ghgg's own FetchBatch and compare
              the grip / block / finger trajectories with those the plain stepper (mujoco_versions.py run) wrote
              under mujoco 4.1 (mujoco_versions/traj_4.1.0.npz); writes mujoco_versions/crosscheck.json.

    .venv/bin/python experiments/pick_physics/mujoco_versions_setup.py export
    .venv/bin/python experiments/pick_physics/mujoco_versions_setup.py crosscheck

Both read and write results/pick_physics/mujoco_versions/ (or $MUJOCO_VERSIONS_DATA, as mujoco_versions.py).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np

from ghgg.envs.scenes import FETCH_PICK_NO_OBSTACLE as SCENE
from ghgg.envs.sim.batch import FetchBatch
from ghgg.envs.sim.model import build_model, build_spec, fetch_asset_dir

OUT = Path(os.environ.get("MUJOCO_VERSIONS_DATA",
                          Path(__file__).resolve().parents[2] / "results" / "pick_physics" / "mujoco_versions"))
XML = OUT / "FetchPickNoObstacle.xml"
N_RESETS = 200

# (pattern, replacement, why): the edits that make mujoco 4.1's MJCF parse in mujoco 2.3.7.
XML_EDITS = (
    (r' colorspace="[^"]*"', "", "texture colorspace (new in 3.x; visual only)"),
    (r' content_type="[^"]*"', "", "mesh content_type (new in 3.x; the files are .stl either way)"),
    (r' input="[^"]*"', "", "general actuator input=\"pos\" (new in 4.x; gain/bias parameters carry the position "
                          "servo: gainprm 30000, biasprm 0 -30000, biastype affine)"),
    (r'type="directional"', 'directional="true"', "light type=\"directional\" is 2.3.7's directional=\"true\" "
                                                  "(visual only)"),
)


def compare_models(ours: mujoco.MjModel, theirs: mujoco.MjModel) -> tuple[list[str], int]:
    """The names of the MjModel arrays and solver options that differ, and how many arrays were compared."""
    differing, compared = [], 0
    for name in dir(ours):
        if name.startswith("_"):
            continue
        try:
            a, b = getattr(ours, name), getattr(theirs, name)
        except Exception:  # noqa: BLE001 - some properties cannot be read
            continue
        if isinstance(a, np.ndarray):
            compared += 1
            if a.shape != b.shape or not np.array_equal(a, b, equal_nan=True):
                differing.append(name)
    for field in ("timestep", "iterations", "ls_iterations", "tolerance", "ls_tolerance", "solver", "cone",
                  "integrator", "jacobian", "impratio", "disableflags", "enableflags", "noslip_iterations",
                  "ccd_iterations", "ccd_tolerance"):
        if getattr(ours.opt, field) != getattr(theirs.opt, field):
            differing.append(f"opt.{field}")
    return differing, compared


def _num(values) -> str:
    return " ".join(repr(float(v)) for v in np.ravel(values))


_ALT = {mujoco.mjtOrientation.mjORIENTATION_AXISANGLE: ("axisangle", 4),
        mujoco.mjtOrientation.mjORIENTATION_XYAXES: ("xyaxes", 6),
        mujoco.mjtOrientation.mjORIENTATION_ZAXIS: ("zaxis", 3),
        mujoco.mjtOrientation.mjORIENTATION_EULER: ("euler", 3)}


def _full_precision(spec: mujoco.MjSpec, xml: str) -> tuple[str, int]:
    """Rewrite the frames, sizes and inertials that MjSpec.to_xml prints with 6 significant digits (compiled values)
    with the spec's own values at full precision, so that the XML recompiles to the identical model."""
    root = ET.fromstring(xml)
    lookup = {"body": spec.body, "geom": spec.geom, "site": spec.site, "camera": spec.camera}
    patched = 0

    def orient(elem, obj):
        for key in ("quat", "axisangle", "xyaxes", "zaxis", "euler"):
            elem.attrib.pop(key, None)
        alt = obj.alt
        if alt.type in _ALT:
            key, n = _ALT[alt.type]
            elem.set(key, _num(np.asarray(getattr(alt, key))[:n]))
        else:
            elem.set("quat", _num(obj.quat))

    for elem in root.iter():
        name = elem.get("name")
        if elem.tag not in lookup or not name or elem.tag == "body" and name == "world":
            continue
        obj = lookup[elem.tag](name)
        if obj is None:
            continue
        elem.set("pos", _num(obj.pos))
        orient(elem, obj)
        if elem.tag in ("geom", "site"):
            elem.set("size", _num(obj.size))
        if elem.tag == "body":
            inertial = elem.find("inertial")
            if inertial is not None and obj.explicitinertial:
                inertial.set("pos", _num(obj.ipos))
                for key in ("quat", "axisangle", "xyaxes", "zaxis", "euler", "fullinertia"):
                    inertial.attrib.pop(key, None)
                inertial.set("quat", _num(obj.iquat))
                inertial.set("mass", repr(float(obj.mass)))
                inertial.set("diaginertia", _num(obj.inertia))
        patched += 1
    return ET.tostring(root, encoding="unicode"), patched


def mjcf_for_mujoco2(scene) -> tuple[str, list[dict]]:
    """ghgg's model of the scene as MJCF that mujoco 2.3.7 parses, and the edits that made it so."""
    spec = build_spec(scene)
    assets = fetch_asset_dir()
    spec.meshdir = str((assets / ".." / "stls" / "fetch").resolve())
    spec.texturedir = str((assets / ".." / "textures").resolve())
    # build_model sets the weld's anchor and relative pose to identity after compiling (Gymnasium's
    # reset_mocap_welds); in MJCF that is relpose="0 0 0 1 0 0 0" (and anchor 0 0 0, the default).
    for eq in spec.equalities:
        if eq.type == mujoco.mjtEq.mjEQ_WELD:
            data = np.array(eq.data)
            data[:10] = (0, 0, 0, 0, 0, 0, 1, 0, 0, 0)
            eq.data = data
    xml, n_patched = _full_precision(spec, spec.to_xml())
    edits = [{"edit": "pos / quat (or euler, ...) / size / inertial of bodies, geoms, sites, cameras rewritten at "
                      "full float precision from the MjSpec (to_xml writes the compiled values with 6 digits)",
              "count": n_patched, "why": "so that the XML compiles to exactly ghgg's model (checked below)"}]
    for pattern, replacement, why in XML_EDITS:
        xml, n = re.subn(pattern, replacement, xml)
        edits.append({"edit": f"{pattern} -> {replacement!r}", "count": n, "why": why})
    return xml, edits


def export(n_resets: int = N_RESETS) -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    xml, edits = mjcf_for_mujoco2(SCENE)
    XML.write_text(xml)

    # The exported XML must compile, under 4.1, to the very model ghgg builds.
    ours = build_model(SCENE)
    theirs = mujoco.MjModel.from_xml_path(str(XML))
    differing, compared = compare_models(ours, theirs)
    print(f"exported {XML} ({len(xml)} chars); compared {compared} MjModel arrays under mujoco "
          f"{mujoco.__version__}: differing {differing or 'none'}")
    # Two 4.x-only fields cannot be written for 2.3.7 and are left at the XML defaults; both were checked to change
    # no trajectory bit for bit (150 random env steps with contacts, mujoco 4.1): actuator_ctrlspec (the
    # input="pos" signature, stripped) and eq_data[:, 11] of the weld (1 after build_spec's compile, 0 from the XML).
    inert = [n for n in differing if n == "actuator_ctrlspec"
             or n == "eq_data" and np.array_equal(ours.eq_data[:, :11], theirs.eq_data[:, :11])]
    bad = [n for n in differing if n not in inert]

    # Reset states: FetchBatch.reset with env k seeded default_rng(k) (seed list [0..N-1]).
    batch = FetchBatch(SCENE, n_resets, nthread=1)
    batch.reset(seed=list(range(n_resets)))
    fields = ("qpos", "qvel", "ctrl", "act", "mocap_pos", "mocap_quat", "qacc_warmstart", "qfrc_applied",
              "xfrc_applied")
    states = {f: [] for f in fields}
    time = []
    for i in range(n_resets):
        d = batch.get_data(i)
        for f in fields:
            states[f].append(np.array(getattr(d, f)))
        time.append(d.time)
    obj_adr = int(batch.model.jnt_qposadr[mujoco.mj_name2id(batch.model, mujoco.mjtObj.mjOBJ_JOINT,
                                                              "object0:joint")])
    out = {f: np.stack(v) for f, v in states.items()}
    out["time"] = np.array(time)
    out["object_start"] = out["qpos"][:, obj_adr:obj_adr + 3].copy()
    out["goal"] = batch.goals
    out["seed"] = np.arange(n_resets)
    out["weld_eq_data"] = np.array(batch.model.eq_data)  # for the record; the XML carries it
    np.savez_compressed(OUT / "resets.npz", **out)
    (OUT / "export.json").write_text(json.dumps({
        "mujoco": mujoco.__version__, "xml": f"{OUT.name}/{XML.name}", "xml_edits": edits,
        "arrays_compared": compared, "arrays_differing_from_build_model": differing,
        "differing_but_dynamically_inert": inert,
        "n_resets": n_resets, "reset_seeds": "FetchBatch.reset(seed=list(range(N))) -> env k: default_rng(k)",
    }, indent=2) + "\n")
    print(f"wrote {OUT / 'resets.npz'} ({n_resets} resets) and export.json; nonzero warmstart in resets: "
          f"{bool(np.abs(out['qacc_warmstart']).max() > 0)}")
    if bad:
        sys.exit(f"the exported XML does not compile to ghgg's model: {bad}")


def crosscheck(n_per_set: int) -> None:
    actions = np.load(OUT / "actions.npz")
    traj = np.load(OUT / f"traj_{mujoco.__version__}.npz")
    report = {"mujoco": mujoco.__version__, "engine": "ghgg.envs.sim.FetchBatch (mujoco.batch), nthread=1",
              "compared_with": f"traj_{mujoco.__version__}.npz (plain mj_step stepper)"}
    for name in ("scripted", "random"):
        act = actions[f"{name}_actions"][:n_per_set]  # (E, T, 4)
        seeds = actions[f"{name}_reset"][:n_per_set]
        n, steps = act.shape[:2]
        batch = FetchBatch(SCENE, n, nthread=1)
        obs = batch.reset(seed=[int(s) for s in seeds])["observation"]
        grip = np.empty((n, steps + 1, 3))
        block = np.empty((n, steps + 1, 3))
        fingers = np.empty((n, steps + 1, 2))
        grip[:, 0], block[:, 0], fingers[:, 0] = obs[:, 0:3], obs[:, 3:6], obs[:, 9:11]
        for t in range(steps):
            obs = batch.step(act[:, t]).observation["observation"]
            grip[:, t + 1], block[:, t + 1], fingers[:, t + 1] = obs[:, 0:3], obs[:, 3:6], obs[:, 9:11]
        theirs = {k: traj[f"{name}_{k}"][:n] for k in ("grip", "block", "fingers")}
        entry = {"episodes": int(n), "steps": int(steps)}
        for key, ours in (("grip", grip), ("block", block), ("fingers", fingers)):
            diff = np.abs(ours - theirs[key])
            entry[f"{key}_max_abs_diff"] = float(diff.max())
            entry[f"{key}_bitwise_equal"] = bool(np.array_equal(ours, theirs[key]))
        report[name] = entry
        print(name, entry)
    (OUT / "crosscheck.json").write_text(json.dumps(report, indent=2) + "\n")
    print(f"wrote {OUT / 'crosscheck.json'}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("mode", choices=("export", "crosscheck"))
    parser.add_argument("--episodes", type=int, default=200, help="crosscheck: episodes per action set")
    parser.add_argument("--resets", type=int, default=N_RESETS, help=f"export: reset states (default {N_RESETS})")
    args = parser.parse_args()
    if args.mode == "export":
        export(args.resets)
    else:
        crosscheck(args.episodes)


if __name__ == "__main__":
    main()
