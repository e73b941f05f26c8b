"""`TrainConfig`, every setting of a run; config dataclasses to and from plain data; `key=value` overrides."""

from __future__ import annotations

import dataclasses
import enum
import types
import typing
from dataclasses import dataclass, field
from typing import Any

from ghgg.core.agent import AgentConfig
from ghgg.core.curriculum import CurriculumConfig, Method
from ghgg.core.replay import ReplayConfig


def config_to_dict(config: Any) -> dict[str, Any]:
    """Nested plain data (JSON-able) of a config dataclass; tuples become lists."""
    def plain(value: Any) -> Any:
        if dataclasses.is_dataclass(value):
            return {f.name: plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
        if isinstance(value, tuple):
            return [plain(v) for v in value]
        if isinstance(value, enum.Enum):
            return value.value
        return value

    return plain(config)


def _convert(value: Any, annotation: Any, where: str) -> Any:
    """`value` (from JSON or the command line) as the field's declared type, or a ValueError naming the field."""
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        options = typing.get_args(annotation)
        if value is None or (isinstance(value, str) and value.lower() == "none"):
            if type(None) in options:
                return None
        for option in options:
            if option is type(None):
                continue
            try:
                return _convert(value, option, where)
            except ValueError:
                continue
        raise ValueError(f"{where}: expected {annotation}, found {value!r}")
    if origin is tuple:
        if isinstance(value, str):
            value = [v for v in value.replace("x", ",").split(",") if v]
        item_type = typing.get_args(annotation)[0]
        return tuple(_convert(v, item_type, where) for v in value)
    if isinstance(annotation, type) and issubclass(annotation, enum.Enum):
        if isinstance(value, annotation):
            return value
        try:
            return annotation(value)
        except ValueError:
            raise ValueError(f"{where}: expected one of {[m.value for m in annotation]}, found {value!r}") from None
    if dataclasses.is_dataclass(annotation):
        if not isinstance(value, dict):
            raise ValueError(f"{where}: expected a table of fields, found {value!r}")
        return config_from_dict(annotation, value, where)
    if annotation is bool:
        if isinstance(value, bool):
            return value
        if isinstance(value, str) and value.lower() in ("true", "1", "yes", "false", "0", "no"):
            return value.lower() in ("true", "1", "yes")
        raise ValueError(f"{where}: expected true or false, found {value!r}")
    if annotation is int:
        if isinstance(value, bool):
            raise ValueError(f"{where}: expected an integer, found {value!r}")
        original = value
        if isinstance(value, str):
            try:
                value = float(value) if any(c in value for c in ".eE") else int(value)
            except ValueError:
                raise ValueError(f"{where}: expected an integer, found {original!r}") from None
        if not isinstance(value, (int, float)) or (isinstance(value, float) and not value.is_integer()):
            raise ValueError(f"{where}: expected an integer, found {original!r}")
        return int(value)
    if annotation is float:
        try:
            return float(value)
        except (TypeError, ValueError):
            raise ValueError(f"{where}: expected a number, found {value!r}") from None
    if annotation is str:
        if not isinstance(value, str):
            raise ValueError(f"{where}: expected a string, found {value!r}")
        return value
    return value


def config_from_dict(cls: type, raw: dict[str, Any], where: str = "config") -> Any:
    """Build config dataclass `cls` from plain data; unknown keys are errors, missing ones take defaults."""
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(raw) - names)
    if unknown:
        raise ValueError(f"{where}: unknown key(s) {unknown}; allowed keys are {sorted(names)}")
    values = {name: _convert(value, hints[name], f"{where}.{name}") for name, value in raw.items()}
    return cls(**values)


def apply_overrides(config: Any, overrides: list[str]) -> Any:
    """A copy of `config` with `section.field=value` overrides applied, e.g. ``agent.actor_lr=3e-4``, in order.

    ``preset=NAME`` applies the overrides of that recipe (`PRESETS`) where it stands, and records its name.
    """
    raw = config_to_dict(config)
    for override in _expand_presets(overrides):
        key, sep, value = override.partition("=")
        if not sep:
            raise ValueError(f"override {override!r}: expected KEY=VALUE, e.g. agent.gamma=0.98")
        *sections, name = key.strip().split(".")
        target = raw
        for section in sections:
            if not isinstance(target.get(section), dict):
                raise ValueError(f"override {override!r}: {section!r} is not a config section; "
                                 f"sections are {sorted(k for k, v in raw.items() if isinstance(v, dict))}")
            target = target[section]
        if name not in target:
            raise ValueError(f"override {override!r}: unknown key {name!r}; allowed keys are {sorted(target)}")
        target[name] = value.strip()
    return config_from_dict(type(config), raw)


# Named recipes: the overrides each applies to the defaults (the authors' settings, "paper"). A run records the
# recipe it started from in TrainConfig.preset, and config.json holds every value it resolved to.
PRESETS: dict[str, tuple[str, ...]] = {
    "paper": (),
    # ghgg's improved recipe, chosen on FetchPickNoObstacle and FetchPickObstacle only (results/plus/README.md):
    # the critic's target is MHER(λ)'s λ-return over the 1..3-step relabelled returns.
    "plus": ("agent.return_steps=3", "agent.return_lambda=0.7"),
}


def _expand_presets(overrides: list[str]) -> list[str]:
    """The overrides with each ``preset=NAME`` preceded by what it sets: first the defaults of every key that any
    preset sets (so that ``preset=paper`` after ``preset=plus`` is the paper's recipe again), then NAME's own."""
    expanded = []
    for override in overrides:
        key, _, name = override.partition("=")
        if key.strip() == "preset":
            if name.strip() not in PRESETS:
                raise ValueError(f"override {override!r}: expected one of the presets {sorted(PRESETS)}")
            defaults = config_to_dict(TrainConfig())
            for preset_key in dict.fromkeys(o.partition("=")[0] for recipe in PRESETS.values() for o in recipe):
                value = defaults
                for part in preset_key.split("."):
                    value = value[part]
                expanded.append(f"{preset_key}={value}")
            expanded += PRESETS[name.strip()]
        expanded.append(override)
    return expanded


@dataclass(frozen=True)
class TrainConfig:
    """A training run; every value has the authors' default except rollout_batch (theirs is 1)."""

    scene: str = "FetchPushLabyrinth"  # built-in scene name or path of a .toml scene
    method: Method = Method.GHGG  # HER, HGG or GHGG (config.json, the command line: "her", "hgg", "ghgg")
    preset: str = "paper"  # the recipe the run started from (PRESETS): "paper", the authors', or "plus"
    iterations: int = 300  # iterations to run (each: episodes_per_iteration episodes)
    seed: int = 0  # seeds every random stream of the run
    episodes_per_iteration: int = 50  # K = M: target tasks and episodes per iteration
    rollout_batch: int = 50  # episodes simulated together; 1 reproduces the authors' schedule
    updates_per_episode: int = 20  # DDPG updates per episode rolled out
    target_update_every: int = 20  # updates between polyak target updates
    warmup_steps: int = 10_000  # env steps of uniform random actions before the first update
    random_action_prob: float = 0.3  # probability of a uniform random exploration action
    action_noise_std: float = 0.2  # std of the Gaussian noise added to π(s) when exploring
    normalizer_samples_per_episode: int = 256  # relabelled transitions per episode for the normaliser
    eval_episodes: int = 100  # deterministic test episodes after every iteration
    tensorboard: bool = False  # also write TensorBoard events (needs tensorboardX)
    agent: AgentConfig = field(default_factory=AgentConfig)
    replay: ReplayConfig = field(default_factory=ReplayConfig)
    curriculum: CurriculumConfig = field(default_factory=CurriculumConfig)

    def __post_init__(self) -> None:
        if not isinstance(self.method, Method):  # a string given in Python: parsed here, once
            object.__setattr__(self, "method", Method.parse(self.method))
        if self.preset not in PRESETS:
            raise ValueError(f"preset: expected one of {sorted(PRESETS)}, found {self.preset!r}")
        positive = ("iterations", "episodes_per_iteration", "rollout_batch", "target_update_every",
                    "normalizer_samples_per_episode", "eval_episodes")
        for name in positive:
            value = getattr(self, name)
            if not isinstance(value, int) or value < 1:
                raise ValueError(f"{name}: expected an integer >= 1, found {value!r}")
        for name in ("updates_per_episode", "warmup_steps"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name}: expected an integer >= 0, found {getattr(self, name)!r}")
        if self.episodes_per_iteration % self.rollout_batch:
            raise ValueError(f"rollout_batch: must divide episodes_per_iteration={self.episodes_per_iteration}, "
                             f"found {self.rollout_batch}")
        if not 0.0 <= self.random_action_prob <= 1.0:
            raise ValueError(f"random_action_prob: expected a value in [0, 1], found {self.random_action_prob}")
        if self.action_noise_std < 0:
            raise ValueError(f"action_noise_std: expected >= 0, found {self.action_noise_std}")
        # update_many counts target updates within each call, and a call runs the updates of one rollout batch.
        per_call = self.rollout_batch * self.updates_per_episode
        if per_call and per_call % self.target_update_every:
            lost = ("no target update ever happens" if self.target_update_every > per_call else
                    f"the last {per_call % self.target_update_every} updates of every call are never followed by one")
            raise ValueError(
                f"target_update_every={self.target_update_every}: target updates are counted within each fused call "
                f"of rollout_batch × updates_per_episode = {self.rollout_batch} × {self.updates_per_episode} = "
                f"{per_call} updates, so {lost}. Fix: make target_update_every divide {per_call} (e.g. "
                f"target_update_every={self.updates_per_episode}, once per episode), or change rollout_batch or "
                f"updates_per_episode")
