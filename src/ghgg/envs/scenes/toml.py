"""Scenes to and from plain data: the tables of a TOML scene file and of a run's config.json."""

from __future__ import annotations

import dataclasses
import difflib
from typing import Any

from ghgg.envs.scenes.model import (
    _ENUM_FIELDS,
    _PHYSICS_ENUM_FIELDS,
    PHYSICS_FIELDS,
    Box,
    GoalDistribution,
    Scene,
    ScenePhysics,
    SceneError,
    Vec3,
    _is_vec3,
)

# The physics switches go in a [physics] table, or flat among the scene's keys as before they were grouped (older
# run directories' config.json and TOML files have them so).
_SCENE_KEYS = {f.name for f in dataclasses.fields(Scene)} | set(PHYSICS_FIELDS)
_REQUIRED_KEYS = {"name", "tables", "field", "object_start", "goal", "gripper", "gripper_start"}
_BOX_KEYS = {"center", "half_size"}
_GOAL_KEYS = {"box", "points", "air_probability"}
_BOX_FORM = "{ center = [x, y, z], half_size = [hx, hy, hz] }"


def _unknown(found: dict, allowed: set[str], where: str) -> None:
    unknown = sorted(set(found) - allowed)
    if unknown:
        hints = [f"{close[0]!r} for {key!r}" for key in unknown
                 if (close := difflib.get_close_matches(key, allowed, n=1, cutoff=0.7))]
        hint = f" (did you mean {', '.join(hints)}?)" if hints else ""
        raise SceneError(f"{where}: unknown key(s) {unknown}{hint}; allowed keys are {sorted(allowed)}")


def _vec3(raw: Any, where: str, form: str = "[x, y, z]") -> Vec3:
    if not _is_vec3(raw):
        raise SceneError(f"{where}: expected 3 numbers {form}, found {raw!r}")
    return tuple(float(v) for v in raw)  # type: ignore[return-value]


def _box(raw: Any, where: str) -> Box:
    if not isinstance(raw, dict):
        raise SceneError(f"{where}: expected a table {_BOX_FORM}, found {raw!r}")
    _unknown(raw, _BOX_KEYS, where)
    missing = sorted(_BOX_KEYS - set(raw))
    if missing:
        raise SceneError(f"{where}: missing key(s) {missing}; expected {_BOX_FORM}")
    return Box(_vec3(raw["center"], f"{where}.center"), _vec3(raw["half_size"], f"{where}.half_size", "[hx, hy, hz]"))


def _boxes(raw: Any, where: str) -> tuple[Box, ...]:
    if not isinstance(raw, list):
        raise SceneError(f"{where}: expected an array of boxes [{_BOX_FORM}, ...], found {raw!r}")
    return tuple(_box(b, f"{where}[{i}]") for i, b in enumerate(raw))


def _goal(raw: Any) -> GoalDistribution:
    if not isinstance(raw, dict):
        raise SceneError(f"goal: expected a table with `box` = {_BOX_FORM} or `points` = [[x, y, z], ...], "
                         f"found {raw!r}")
    _unknown(raw, _GOAL_KEYS, "goal")
    points = raw.get("points", [])
    if not isinstance(points, list):
        raise SceneError(f"goal.points: expected an array of points [[x, y, z], ...], found {points!r}")
    return GoalDistribution(
        box=_box(raw["box"], "goal.box") if "box" in raw else None,
        points=tuple(_vec3(p, f"goal.points[{i}]") for i, p in enumerate(points)),
        air_probability=raw.get("air_probability", 1.0))  # validate_scene checks it


def _physics(raw: dict[str, Any]) -> tuple[ScenePhysics, str]:
    """The ScenePhysics of a scene's plain data, from its ``physics`` table or its flat keys (not both), and the
    prefix its errors' names take (``physics.`` for the table, none for flat keys, named as the user wrote them)."""
    flat = {key: raw[key] for key in PHYSICS_FIELDS if key in raw}
    if "physics" not in raw:
        table, prefix = flat, ""
    else:
        table, prefix = raw["physics"], "physics."
        if not isinstance(table, dict):
            raise SceneError(f"physics: expected a table of {list(PHYSICS_FIELDS)}, found {table!r}")
        if flat:
            raise SceneError(f"physics: {', '.join(sorted(flat))} given both in the [physics] table and at the top "
                             "level; keep the [physics] table only")
        _unknown(table, set(PHYSICS_FIELDS), "physics")
    values = dict(table)
    for name, kind in _PHYSICS_ENUM_FIELDS:
        if name in table:
            options = [m.value for m in kind]
            if table[name] not in options:
                raise SceneError(f"{prefix}{name}: expected one of {options}, found {table[name]!r}")
            values[name] = kind(table[name])
    if "finger_start" in table:  # validate_scene checks the entries
        if not (isinstance(table["finger_start"], list) and len(table["finger_start"]) == 2):
            raise SceneError(f"{prefix}finger_start: expected 2 numbers [right, left], found {table['finger_start']!r}")
        values["finger_start"] = tuple(table["finger_start"])
    return ScenePhysics(**values), prefix


def scene_from_dict(raw: dict[str, Any], where: str | None = None) -> Scene:
    """Build and validate a Scene from plain data (as parsed from TOML).

    The `ScenePhysics` switches may be a ``physics`` table or flat keys (older files and run directories).

    Raises:
        SceneError: naming the field (``obstacles[0].center: ...``), prefixed with ``where`` (e.g. the file).
    """
    try:
        if not isinstance(raw, dict):
            raise SceneError(f"expected a table of scene fields, found {raw!r}")
        _unknown(raw, _SCENE_KEYS, "scene")
        missing = sorted(_REQUIRED_KEYS - set(raw))
        if missing:
            raise SceneError(f"scene: missing key(s) {missing}")
        values = {key: value for key, value in raw.items() if key not in PHYSICS_FIELDS}
        values["physics"], physics_prefix = _physics(raw)
        values["tables"] = _boxes(raw["tables"], "tables")
        values["obstacles"] = _boxes(raw.get("obstacles", []), "obstacles")
        values["field"] = _box(raw["field"], "field")
        values["object_start"] = _box(raw["object_start"], "object_start")
        values["goal"] = _goal(raw["goal"])
        for name, kind in _ENUM_FIELDS:
            if name in raw:
                options = [m.value for m in kind]
                if raw[name] not in options:
                    raise SceneError(f"{name}: expected one of {options}, found {raw[name]!r}")
                values[name] = kind(raw[name])
        values["gripper_start"] = _vec3(raw["gripper_start"], "gripper_start")
        if "graph_shape" in raw:  # validate_scene checks the entries
            if not (isinstance(raw["graph_shape"], list) and len(raw["graph_shape"]) == 3):
                raise SceneError(f"graph_shape: expected 3 integers [n_x, n_y, n_z], found {raw['graph_shape']!r}")
            values["graph_shape"] = tuple(raw["graph_shape"])
        try:
            return Scene(**values)
        except SceneError as error:  # the validation names physics.<key>: name it as the data does
            message = str(error)
            if message.startswith("physics.") and not physics_prefix:
                raise SceneError(message[len("physics."):]) from None
            raise
    except SceneError as error:
        if where is None:
            raise
        raise SceneError(f"{where}: {error}") from None


def scene_to_dict(scene: Scene) -> dict[str, Any]:
    """Plain data (JSON/TOML-able) that `scene_from_dict` turns back into an equal Scene."""
    def box(b: Box) -> dict[str, list[float]]:
        return {"center": list(b.center), "half_size": list(b.half_size)}

    raw = {f.name: getattr(scene, f.name) for f in dataclasses.fields(Scene)}
    raw["tables"] = [box(b) for b in scene.tables]
    raw["obstacles"] = [box(b) for b in scene.obstacles]
    raw["field"] = box(scene.field)
    raw["object_start"] = box(scene.object_start)
    goal: dict[str, Any] = {"air_probability": scene.goal.air_probability}
    if scene.goal.box is not None:
        goal["box"] = box(scene.goal.box)
    else:
        goal["points"] = [list(p) for p in scene.goal.points]
    raw["goal"] = goal
    for name, _ in _ENUM_FIELDS:
        raw[name] = getattr(scene, name).value
    raw["gripper_start"] = list(scene.gripper_start)
    raw["graph_shape"] = list(scene.graph_shape)
    physics = {f.name: getattr(scene.physics, f.name) for f in dataclasses.fields(ScenePhysics)}
    for name, _ in _PHYSICS_ENUM_FIELDS:
        physics[name] = physics[name].value
    if scene.physics.finger_start is None:
        del physics["finger_start"]  # TOML has no null; a missing key reads back as None
    else:
        physics["finger_start"] = list(scene.physics.finger_start)
    raw["physics"] = physics
    return raw
