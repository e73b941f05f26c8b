"""ghgg.training.config: closed sets of choices are enums in the config and plain strings on the command line and on disk."""

from __future__ import annotations

import dataclasses

import json

import pytest

from ghgg.core.agent import AgentConfig, TargetClip
from ghgg.core.curriculum import CurriculumConfig, Method
from ghgg.core.graph import OutOfField
from ghgg.core.learned_distance import LearnedDistanceConfig
from ghgg.core.replay import Prioritization, ReplayConfig
from ghgg.runs.rundir import config_hash
from ghgg.training.config import PRESETS, TrainConfig, apply_overrides, config_from_dict, config_to_dict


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


# config_to_dict(TrainConfig()) and its hash as ghgg wrote them before TrainConfig.method and
# CurriculumConfig.out_of_field held enums: run directories of that code must keep resuming (their checkpoint
# manifests hold this hash), so what the configs turn into must not change.
EARLIER_DEFAULT = json.loads(
    '{"scene": "FetchPushLabyrinth", "method": "ghgg", "iterations": 400, "seed": 0, "episodes_per_iteration": 50, '
    '"rollout_batch": 50, "updates_per_episode": 20, "target_update_every": 20, "warmup_steps": 10000, '
    '"random_action_prob": 0.3, "action_noise_std": 0.2, "normalizer_samples_per_episode": 256, "eval_episodes": 100, '
    '"tensorboard": false, "agent": {"hidden_size": 256, "hidden_layers": 3, "actor_lr": 0.001, "critic_lr": 0.001, '
    '"gamma": 0.98, "target_clip": "next_value", "polyak": 0.95, "action_l2": 1.0, "batch_size": 256, '
    '"norm_clip": 5.0, "norm_std_floor": 0.01}, "replay": {"capacity_episodes": 10000, "relabel_ratio": 0.8, '
    '"energy_clip": 0.5, "step_time": 0.04, "gravity": 9.81, "prioritization": "energy"}, "curriculum": '
    '{"start_distance_weight": 3.0, "lipschitz": 5.0, "pool_size": 1000, "min_object_motion": 0.01, '
    '"goal_noise": true, "max_dis_samples": 1000, "stop_fraction": null, "stop_check_targets": 50, '
    '"graph_shape": null, "graph_margin": 0.02, "out_of_field": "extend"}}')
EARLIER_DEFAULT_HASH = "d09361bb150067cc4bedb9e5d305796f0d700261f279f2aed78d45e632ae77ae"
EARLIER_OTHER_HASH = "b8b92383d04f333d7928bcc0c22d0534efa46bc86f5f1be2d1cb0f74221b2302"


def test_configs_turn_into_the_same_plain_data_and_hash_as_before_the_enums():
    earlier = apply_overrides(TrainConfig(), ["curriculum.out_of_field=extend"])  # the default then
    # fields added since, at the value runs had before
    added_later = {"curriculum": {"graph_neighbourhood": 1, "line_of_sight": False, "lift_noise": 0.0,
                                  "frontier_bonus": 0.0, "frontier_neighbours": 10,
                                  "learned_distance": dataclasses.asdict(LearnedDistanceConfig())},
                   "agent": {"return_steps": 1, "return_lambda": 0.7, "critic_layer_norm": False,
                             "twin_critics": False, "target_noise": 0.0, "target_noise_clip": 0.5}, "replay": {"actual_ratio": 0.0}}
    assert config_to_dict(earlier) == {**EARLIER_DEFAULT, "preset": "paper", "iterations": 300,  # 400 before
                                       **{section: {**EARLIER_DEFAULT[section], **fields}
                                          for section, fields in added_later.items()}}
    assert config_hash(earlier) == EARLIER_DEFAULT_HASH
    other = apply_overrides(TrainConfig(), ["method=hgg", "rollout_batch=1", "curriculum.out_of_field=authors",
                                            "curriculum.graph_shape=11x11x5", "curriculum.stop_fraction=0.6"])
    assert config_hash(other) == EARLIER_OTHER_HASH
    assert config_from_dict(TrainConfig, EARLIER_DEFAULT) == dataclasses.replace(earlier, iterations=400)
    wider = apply_overrides(earlier, ["curriculum.graph_neighbourhood=3"])
    assert wider.curriculum.graph_neighbourhood == 3 and config_hash(wider) != EARLIER_DEFAULT_HASH
    with pytest.raises(ValueError, match=r"curriculum.graph_neighbourhood: expected an integer >= 1, found 0"):
        apply_overrides(earlier, ["curriculum.graph_neighbourhood=0"])


def test_method_and_out_of_field_are_parsed_once_into_their_enums():
    config = apply_overrides(TrainConfig(), ["method=her", "curriculum.out_of_field=extend"])
    assert config.method is Method.HER and config.curriculum.out_of_field is OutOfField.EXTEND
    assert TrainConfig(method="hgg").method is Method.HGG  # a string given in Python too
    assert CurriculumConfig(out_of_field="authors").out_of_field is OutOfField.AUTHORS
    with pytest.raises(ValueError, match=r"method: expected one of \['her', 'hgg', 'ghgg', 'ldhgg'\], found 'hger'"):
        apply_overrides(TrainConfig(), ["method=hger"])
    with pytest.raises(ValueError, match=r"out_of_field: expected one of \['extend', 'authors'\], found 'clip'"):
        apply_overrides(TrainConfig(), ["curriculum.out_of_field=clip"])


def test_target_updates_that_would_never_happen_are_refused():
    assert TrainConfig().target_update_every == 20  # 50 x 20 updates per call, every 20: fine
    TrainConfig(rollout_batch=1)  # the authors' schedule, 1 x 20, every 20: fine
    TrainConfig(updates_per_episode=0, target_update_every=7)  # no updates at all: nothing to refuse
    with pytest.raises(ValueError, match=r"target_update_every=40: .*rollout_batch × updates_per_episode = 1 × 20 "
                                         r"= 20 updates, so no target update ever happens. Fix: make "
                                         r"target_update_every divide 20 \(e.g. target_update_every=20"):
        TrainConfig(rollout_batch=1, target_update_every=40)
    with pytest.raises(ValueError, match="target_update_every=3: .* the last 2 updates of every call are never"):
        apply_overrides(TrainConfig(), ["rollout_batch=5", "updates_per_episode=4", "target_update_every=3"])


def test_every_enum_field_takes_its_string_in_python_too():
    assert AgentConfig(target_clip="sum").target_clip is TargetClip.SUM
    assert ReplayConfig(prioritization="uniform").prioritization is Prioritization.UNIFORM
    assert CurriculumConfig(out_of_field="authors").out_of_field is OutOfField.AUTHORS
    assert TrainConfig(method="hgg").method is Method.HGG
    with pytest.raises(ValueError, match="target_clip"):
        AgentConfig(target_clip="clip")
    with pytest.raises(ValueError, match="prioritization"):
        ReplayConfig(prioritization="random")


def test_presets_resolve_as_documented_and_paper_is_the_default():
    assert PRESETS["paper"] == () and TrainConfig().preset == "paper"
    plus = apply_overrides(TrainConfig(), ["preset=plus"])
    assert plus.preset == "plus"
    assert plus == apply_overrides(TrainConfig(), [*PRESETS["plus"], "preset=plus"])
    assert apply_overrides(plus, ["preset=paper"]) == TrainConfig()  # paper undoes plus
    assert plus.curriculum.stop_fraction == 1 and TrainConfig().curriculum.stop_fraction is None  # None: the scene's
    later = apply_overrides(TrainConfig(), ["preset=plus", "curriculum.stop_fraction=0.6"])
    assert later.curriculum.stop_fraction == 0.6
    assert config_hash(apply_overrides(TrainConfig(), ["preset=paper"])) == config_hash(TrainConfig())
    with pytest.raises(ValueError, match=r"override 'preset=fast': expected one of the presets \['paper', 'plus'\]"):
        apply_overrides(TrainConfig(), ["preset=fast"])
    with pytest.raises(ValueError, match="preset: expected one of"):
        TrainConfig(preset="fast")
