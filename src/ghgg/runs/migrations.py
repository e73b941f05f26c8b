"""Old run directories read by this ghgg: what their config.json meant when it was written.

Every change to the config or the scene definition that old run directories do not have is answered here, so that
each committed run still loads and resumes: `as_written` fills a config of an older CONFIG_FORMAT with what its
missing fields meant then, `with_paper_settings` gives an older scene definition the G-HGG settings it was run
with, and `without_later_defaults` keeps the configuration hash of a run made before a field existed.
"""

from __future__ import annotations

import dataclasses
import json
from typing import Any

from ghgg.core.learned_distance import LearnedDistanceConfig
from ghgg.envs.scenes import SCENES

# Config fields added after run directories were made, with the value runs had before: left out of the hash at
# that value, so those run directories keep resuming.
_ADDED_LATER = {("curriculum", "graph_neighbourhood"): 1, ("agent", "return_steps"): 1, ("agent", "return_lambda"): 0.7,
                (None, "preset"): "paper", ("replay", "actual_ratio"): 0.0,
                ("curriculum", "learned_distance"): dataclasses.asdict(LearnedDistanceConfig()),
                ("agent", "critic_layer_norm"): False, ("agent", "twin_critics"): False,
                ("agent", "target_noise"): 0.0, ("agent", "target_noise_clip"): 0.5,
                ("curriculum", "line_of_sight"): False, ("curriculum", "lift_noise"): 0.0,
                ("curriculum", "frontier_bonus"): 0.0, ("curriculum", "frontier_neighbours"): 10}


def without_later_defaults(raw: dict[str, Any]) -> dict[str, Any]:
    """A config's plain data without the fields added later that still hold the value runs had before them."""
    for (section, name), earlier in _ADDED_LATER.items():
        fields = raw if section is None else raw[section]
        if fields[name] == earlier:
            del fields[name]
    return raw


def as_written(config: Any, config_format: Any) -> Any:
    """A config.json "config" of an older CONFIG_FORMAT, with what its missing or None fields meant then."""
    if config_format != 1 or not isinstance(config, dict):
        return config
    config = json.loads(json.dumps(config))  # a deep copy
    agent = config.setdefault("agent", {})
    if isinstance(agent, dict):
        agent.setdefault("target_clip", "sum")
    curriculum = config.setdefault("curriculum", {})
    if config.get("method") == "hgg" and isinstance(curriculum, dict) and curriculum.get("stop_fraction") is None:
        curriculum["stop_fraction"] = 1.0  # never
    return config


def with_paper_settings(definition: Any) -> Any:
    """A scene definition with stop_fraction and graph_shape, for older run directories.

    Run directories written before the Scene carried its G-HGG settings have neither key: ghgg then looked the
    settings up by the scene's name (the paper's for the built-in scenes, 0.3 and 31 x 31 x 11 for any other), so
    they are taken from the built-in scene of that name, if there is one; else the Scene's defaults apply.
    """
    if not isinstance(definition, dict) or definition.get("name") not in SCENES:
        return definition
    builtin = SCENES[definition["name"]]
    return {"stop_fraction": builtin.stop_fraction, "graph_shape": list(builtin.graph_shape), **definition}
