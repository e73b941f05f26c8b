"""Scenes to and from plain data: the tables of a TOML scene file and of a run's config.json."""

from __future__ import annotations

import dataclasses
import difflib
from typing import Any

from ghgg.envs.scenes.model import _ENUM_FIELDS, Box, GoalDistribution, Scene, SceneError, Vec3, _is_vec3

_SCENE_KEYS = {f.name for f in dataclasses.fields(Scene)}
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


def scene_from_dict(raw: dict[str, Any], where: str | None = None) -> Scene:
    """Build and validate a Scene from plain data (as parsed from TOML).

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
        values = dict(raw)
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
        for key, length, form in (("finger_start", 2, "2 numbers [right, left]"),
                                  ("graph_shape", 3, "3 integers [n_x, n_y, n_z]")):
            if key in raw:  # validate_scene checks the entries
                if not (isinstance(raw[key], list) and len(raw[key]) == length):
                    raise SceneError(f"{key}: expected {form}, found {raw[key]!r}")
                values[key] = tuple(raw[key])
        return Scene(**values)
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
    if scene.finger_start is None:
        del raw["finger_start"]  # TOML has no null; a missing key reads back as None
    else:
        raw["finger_start"] = list(scene.finger_start)
    return raw
