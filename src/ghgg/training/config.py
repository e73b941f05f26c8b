"""`TrainConfig`, every setting of a run; config dataclasses to and from plain data; `key=value` overrides."""

from __future__ import annotations

import dataclasses
import enum
import math
import os
import types
import typing
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from ghgg.core.agent import AgentConfig
from ghgg.core.checks import FieldChecks, SettingError, typed
from ghgg.core.curriculum import CurriculumConfig, Method
from ghgg.core.replay import ReplayConfig

if TYPE_CHECKING:  # read only: the scene's horizon, lattice and goal region
    from ghgg.envs.scenes import Scene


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


class _NotConvertible(ValueError):
    """A value that is not of a field's declared type: the field's own check names it (`ghgg.core.checks`)."""


# Integers typed as floats ("1e6") are taken where the float is exact; beyond 2**53 it is not, and the value is left
# as the float it was typed as, for the field's check to show (1e+99, not its 100 digits).
_EXACT_FLOAT_INTEGERS = 2 ** 53


def _convert(value: Any, annotation: Any) -> Any:
    """`value` (from JSON or the command line) as the field's declared type; raises _NotConvertible."""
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
                return _convert(value, option)
            except _NotConvertible:
                continue
        raise _NotConvertible(value)
    if origin is tuple:
        if isinstance(value, str):
            value = [v for v in value.replace("x", ",").split(",") if v]
        if not isinstance(value, (list, tuple)):
            raise _NotConvertible(value)
        item_type = typing.get_args(annotation)[0]
        return tuple(_convert(v, item_type) for v in value)
    if isinstance(annotation, type) and issubclass(annotation, enum.Enum):
        try:
            return value if isinstance(value, annotation) else annotation(value)
        except (ValueError, TypeError):
            raise _NotConvertible(value) from None
    if annotation is bool:
        if isinstance(value, bool):
            return value
        if isinstance(value, str) and value.lower() in ("true", "1", "yes", "false", "0", "no"):
            return value.lower() in ("true", "1", "yes")
        raise _NotConvertible(value)
    if annotation is int:
        number = value
        if isinstance(value, str):
            try:
                number = float(value) if any(c in value for c in ".eEnN") else int(value)
            except ValueError:
                raise _NotConvertible(value) from None
        if isinstance(number, bool) or not isinstance(number, (int, float)):
            raise _NotConvertible(value)
        if isinstance(number, float):
            if not number.is_integer() or abs(number) > _EXACT_FLOAT_INTEGERS:
                raise _NotConvertible(number)
            return int(number)
        return number
    if annotation is float:
        if isinstance(value, bool):
            raise _NotConvertible(value)
        try:
            return float(value)
        except (TypeError, ValueError):
            raise _NotConvertible(value) from None
    if annotation is str:
        if not isinstance(value, str):
            raise _NotConvertible(value)
        return value
    return value


def _type_phrase(annotation: Any) -> str:
    """What a declared type accepts, for the message of a value no check named."""
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        return " or ".join(_type_phrase(a) for a in typing.get_args(annotation))
    if origin is tuple:
        return f"{len(typing.get_args(annotation))} values separated by x"
    if isinstance(annotation, type) and issubclass(annotation, enum.Enum):
        return f"one of {[m.value for m in annotation]}"
    return {int: "an integer", float: "a number", bool: "true or false", str: "a text",
            type(None): "none"}.get(annotation, str(annotation))


def config_from_dict(cls: type, raw: Any, where: str = "") -> Any:
    """Build config dataclass `cls` from plain data; unknown keys are errors, missing ones take defaults.

    where: the section's key (``agent``; "" for TrainConfig), so that errors name each value as it is typed
    (``agent.actor_lr``). A value that is not of its field's type is handed to the dataclass as it is, whose
    checks name it with the range it must lie in (`ghgg.core.checks`).
    """
    prefix = f"{where}." if where else ""
    if not isinstance(raw, dict):
        raise SettingError(where or "config", "a table of fields", raw,
                           f"give {prefix or 'its '}FIELD=VALUE settings, e.g. {prefix}"
                           f"{dataclasses.fields(cls)[0].name}=...")
    hints = typing.get_type_hints(cls)
    names = [f.name for f in dataclasses.fields(cls)]
    unknown = sorted(set(raw) - set(names), key=str)
    if unknown:
        raise ValueError(f"{where or 'config'}: unknown key(s) {unknown}; allowed keys are {sorted(names)}")
    values, unconverted = {}, {}
    for name, value in raw.items():
        if dataclasses.is_dataclass(hints[name]):
            values[name] = config_from_dict(hints[name], value, prefix + name)
            continue
        try:
            values[name] = _convert(value, hints[name])
        except _NotConvertible as error:
            values[name] = unconverted[name] = error.args[0]
    config = cls(**values)
    for name, value in unconverted.items():  # every field has its check: this is for one that would not
        default = next(f.default for f in dataclasses.fields(cls) if f.name == name)
        raise SettingError(prefix + name, _type_phrase(hints[name]), value, f"e.g. {prefix}{name}={typed(default)}")
    return config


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
    # the curriculum never stops generating goals (δ_stop 1: the close fraction cannot exceed it). HER has no
    # curriculum, so for HER it is the paper's recipe.
    "plus": ("curriculum.stop_fraction=1",),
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


MAX_ITERATIONS = 999_999  # goals/NNNNNN.npz, replay/NNNNNN.npz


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
        """Raise SettingError naming the first setting outside its allowed range (a method string given in Python
        becomes the enum). What depends on the scene as well is `check_resources`'."""
        check = FieldChecks(self)
        check.text("scene")
        check.choice("method", Method)
        check.choice("preset", tuple(PRESETS))
        check.integer("iterations", minimum=1, maximum=MAX_ITERATIONS,
                      fix=f"e.g. iterations={TrainConfig.iterations} (goals/ and replay/ files are numbered with "
                          f"6 digits)")
        check.integer("seed", minimum=0)
        for name in ("episodes_per_iteration", "rollout_batch", "target_update_every",
                     "normalizer_samples_per_episode", "eval_episodes"):
            check.integer(name, minimum=1)
        for name in ("updates_per_episode", "warmup_steps"):
            check.integer(name, minimum=0)
        check.number("random_action_prob", low=0, high=1)
        check.number("action_noise_std", low=0)
        check.flag("tensorboard")
        check.section("agent", AgentConfig)
        check.section("replay", ReplayConfig)
        check.section("curriculum", CurriculumConfig)
        if self.episodes_per_iteration % self.rollout_batch:
            total = self.episodes_per_iteration
            divisors = [n for n in range(1, min(total, 10_000) + 1) if not total % n][:8]
            raise check.error("rollout_batch", f"a divisor of episodes_per_iteration={total}",
                              fix=f"e.g. rollout_batch={total} (the divisors: {', '.join(map(str, divisors))}, ...)")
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
        if self.method is not Method.HER and self.curriculum.pool_size < self.episodes_per_iteration:
            raise SettingError("curriculum.pool_size", f"at least episodes_per_iteration={self.episodes_per_iteration} "
                               f"(the matching gives every target task its own pool trajectory)",
                               self.curriculum.pool_size,
                               f"e.g. curriculum.pool_size="
                               f"{max(CurriculumConfig.pool_size, self.episodes_per_iteration)}")


# ------------------------------------------------------------------------------------ what needs the scene too

class MemoryNeed(NamedTuple):
    """One large allocation of a run: what it is, the settings it grows with (as typed), its bytes."""

    what: str
    settings: str
    nbytes: float
    fix: str


def _lattice_points_in(low: np.ndarray, high: np.ndarray, field_low: np.ndarray, field_high: np.ndarray,
                       shape: tuple[int, ...]) -> int:
    """Lattice points of `shape` over the field inside the box [low, high]."""
    count = 1
    for a, n in enumerate(shape):
        axis = np.linspace(field_low[a], field_high[a], n)
        count *= max(1, int(np.count_nonzero((axis >= low[a] - 1e-9) & (axis <= high[a] + 1e-9))))
    return count


def _edge_offsets_count(reach: int) -> float:
    """Offsets an obstacle-graph vertex has edges along (ghgg.core.graph: one of each ± pair, primitive ones only);
    beyond 10 steps the density of primitive vectors, 1/ζ(3), instead of counting them."""
    if reach <= 10:
        steps = range(-reach, reach + 1)
        return sum(1 for x in steps for y in steps for z in steps
                   if next((d for d in (x, y, z) if d), 0) > 0 and math.gcd(x, y, z) == 1)
    return ((2 * reach + 1) ** 3 - 1) / 2 / 1.2020569


def memory_needs(config: TrainConfig, scene: Scene, obs_dim: int, goal_dim: int, action_dim: int) -> list[MemoryNeed]:
    """The run's largest allocations, estimated from the settings before any is made (lower bounds: numpy's
    temporaries and MuJoCo's own data are left out)."""
    steps = scene.max_episode_steps
    horizon = f"max_episode_steps={steps} (the scene's)"
    shorter = ", or a scene of fewer max_episode_steps"
    episode = ((steps + 1) * (obs_dim + goal_dim) + steps * (goal_dim + action_dim)) * 4  # float32
    replay, curriculum, agent = config.replay, config.curriculum, config.agent
    updates = config.rollout_batch * config.updates_per_episode
    transition = ((agent.return_steps + 1) * (obs_dim + goal_dim) + action_dim + 2 * agent.return_steps) * 4
    needs = [
        MemoryNeed("the replay buffer", f"replay.capacity_episodes={replay.capacity_episodes} × {horizon}",
                   replay.capacity_episodes * (episode + 8),
                   f"e.g. replay.capacity_episodes={ReplayConfig.capacity_episodes}{shorter}"),
        MemoryNeed("the update batches sampled at once",
                   f"rollout_batch={config.rollout_batch} × updates_per_episode={config.updates_per_episode} × "
                   f"agent.batch_size={agent.batch_size}", 2.0 * updates * agent.batch_size * transition,
                   f"e.g. agent.batch_size={AgentConfig.batch_size}, updates_per_episode="
                   f"{TrainConfig.updates_per_episode}"),
        MemoryNeed("the exploration episodes of an iteration", f"episodes_per_iteration={config.episodes_per_iteration}"
                   f" × {horizon}", 2.0 * config.episodes_per_iteration * episode,
                   f"e.g. episodes_per_iteration={TrainConfig.episodes_per_iteration}{shorter}"),
        MemoryNeed("the test episodes", f"eval_episodes={config.eval_episodes} × {horizon}",
                   2.0 * config.eval_episodes * episode, f"e.g. eval_episodes={TrainConfig.eval_episodes}{shorter}"),
        MemoryNeed("the normaliser's sample", f"rollout_batch={config.rollout_batch} × "
                   f"normalizer_samples_per_episode={config.normalizer_samples_per_episode}",
                   2.0 * config.rollout_batch * config.normalizer_samples_per_episode * (obs_dim + goal_dim) * 4,
                   f"e.g. normalizer_samples_per_episode={TrainConfig.normalizer_samples_per_episode}"),
        MemoryNeed("the trajectory pool", f"curriculum.pool_size={curriculum.pool_size} × {horizon}",
                   curriculum.pool_size * ((steps + 1) * 3 + obs_dim) * 4,
                   f"e.g. curriculum.pool_size={CurriculumConfig.pool_size}{shorter}"),
    ]
    if config.method is Method.HER:
        return needs
    # The matching's [P, T+1, K] distances and costs (float32 and float64) and the values' network activations.
    points = curriculum.pool_size * (steps + 1)
    needs += [
        MemoryNeed("the goal matching", f"curriculum.pool_size={curriculum.pool_size} × {horizon} × "
                   f"episodes_per_iteration={config.episodes_per_iteration}",
                   points * (config.episodes_per_iteration * 20 + (obs_dim + goal_dim + 2 * agent.hidden_size) * 4),
                   f"e.g. curriculum.pool_size={CurriculumConfig.pool_size}{shorter}"),
        MemoryNeed("the stop check", f"curriculum.stop_check_targets={curriculum.stop_check_targets} × "
                   f"episodes_per_iteration={config.episodes_per_iteration}",
                   curriculum.stop_check_targets * (config.episodes_per_iteration * 32 + 24),
                   f"e.g. curriculum.stop_check_targets={CurriculumConfig.stop_check_targets}"),
    ]
    samples = curriculum.max_dis_samples
    if config.method is Method.HGG:
        needs.append(MemoryNeed("the max_dis estimate", f"curriculum.max_dis_samples={samples} squared",
                                samples * samples * 16.0,
                                f"e.g. curriculum.max_dis_samples={CurriculumConfig.max_dis_samples}"))
        return needs
    shape = tuple(curriculum.graph_shape or scene.graph_shape)
    lattice = math.prod(shape)
    named = (f"curriculum.graph_shape={'x'.join(map(str, shape))}" +
             ("" if curriculum.graph_shape else " (the scene's)"))
    region = scene.goal.region()
    goal_points = _lattice_points_in(region.low, region.high, scene.field.low, scene.field.high, shape)
    offsets = _edge_offsets_count(curriculum.graph_neighbourhood)
    shape_fix = f"e.g. curriculum.graph_shape={'x'.join(map(str, scene.graph_shape))} (the scene's)"
    needs += [
        # per lattice point: the blocked mask, vertex maps, the snapping's distance transform and positions
        MemoryNeed("the obstacle graph's lattice", named, lattice * 90.0, shape_fix),
        # per edge: the sources, targets and weights of both directions, then the CSR matrix
        MemoryNeed("the obstacle graph's edges", f"{named} × curriculum.graph_neighbourhood="
                   f"{curriculum.graph_neighbourhood} ({offsets:,.0f} edges per point)", lattice * offsets * 72.0,
                   f"{shape_fix}, curriculum.graph_neighbourhood=1"),
        # a float32 row per goal-region vertex (and Dijkstra's float64 result), over every vertex
        MemoryNeed("the graph distances from the goal region", f"{named} ({goal_points:,} points in the goal region)",
                   goal_points * lattice * 12.0, shape_fix),
        MemoryNeed("the max_dis estimate", f"curriculum.max_dis_samples={samples} × ({samples} + {named})",
                   samples * (samples + lattice) * 4.0,
                   f"e.g. curriculum.max_dis_samples={CurriculumConfig.max_dis_samples}"),
    ]
    return needs


def physical_memory() -> int:
    """This machine's memory in bytes."""
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


def size_text(nbytes: float) -> str:
    for unit, scale in (("TiB", 2 ** 40), ("GiB", 2 ** 30), ("MiB", 2 ** 20)):
        if nbytes >= scale:
            return f"{nbytes / scale:{',.0f' if nbytes >= 1000 * scale else '.3g'}} {unit}"
    return f"{nbytes / 2 ** 10:.3g} KiB"


def check_with_scene(config: TrainConfig, scene: Scene, obs_dim: int, goal_dim: int, action_dim: int,
                     memory: int | None = None) -> None:
    """What the settings and the scene decide together, checked before a run directory is made: G-HGG's graph
    edges must fit in its lattice, and the run's memory (`memory_needs`) in this machine's (`memory`, default its
    physical memory). Raises SettingError naming the setting."""
    if config.method is Method.GHGG:
        shape = tuple(config.curriculum.graph_shape or scene.graph_shape)
        reach = config.curriculum.graph_neighbourhood
        if reach > min(shape) - 1:
            raise SettingError("curriculum.graph_neighbourhood", f"an integer in 1..{min(shape) - 1} (an edge spans at "
                               f"most the lattice's smallest side, {'x'.join(map(str, shape))} points)", reach,
                               "e.g. curriculum.graph_neighbourhood=1 (the authors' 26-neighbourhood), 2 or 3")
    needs = memory_needs(config, scene, obs_dim, goal_dim, action_dim)
    total = sum(need.nbytes for need in needs)
    memory = physical_memory() if memory is None else memory
    if total <= memory:
        return
    largest = max(needs, key=lambda need: need.nbytes)
    raise ValueError(f"{largest.settings}: {largest.what} would need {size_text(largest.nbytes)} of memory (the "
                     f"run at least {size_text(total)}), more than this machine's {size_text(memory)}. "
                     f"Fix: {largest.fix}")
