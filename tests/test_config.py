"""ghgg.config: closed sets of choices are enums in the config and plain strings on the command line and on disk."""

from __future__ import annotations

import json

import pytest

from ghgg.agent import TargetClip
from ghgg.config import apply_overrides, config_from_dict, config_to_dict
from ghgg.replay import Prioritization
from ghgg.config import TrainConfig


def test_enum_fields_parse_from_strings_and_write_back_as_strings():
    config = apply_overrides(TrainConfig(), ["replay.prioritization=uniform", "agent.target_clip=sum"])
    assert config.replay.prioritization is Prioritization.UNIFORM and config.agent.target_clip is TargetClip.SUM
    raw = json.loads(json.dumps(config_to_dict(config)))
    assert raw["replay"]["prioritization"] == "uniform" and raw["agent"]["target_clip"] == "sum"
    assert config_from_dict(TrainConfig, raw) == config


def test_defaults_are_the_authors():
    config = TrainConfig()
    assert config.agent.target_clip is TargetClip.NEXT_VALUE
    assert config.replay.prioritization is Prioritization.ENERGY


def test_a_value_outside_the_set_names_the_key_and_the_choices():
    with pytest.raises(ValueError, match=r"agent\.target_clip: expected one of \['next_value', 'sum'\], found 'clip'"):
        apply_overrides(TrainConfig(), ["agent.target_clip=clip"])
