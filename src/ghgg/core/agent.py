"""DDPG for goal-conditioned control, in JAX + optax (the HER / HGG / G-HGG authors' defaults).

Everything the learner owns lives in one named pytree, :class:`AgentState`; every function here is a
pure, module-level function of that state (most of them jitted). The state holds only arrays (network
weights, optax Adam moments, running normaliser sums and the scalar hyperparameters from
:class:`AgentConfig`), so it can be checkpointed by flattening it with
``jax.tree_util.tree_flatten_with_path`` and restored into the template that :func:`init_agent` returns
for the same dimensions and config.

Reading order, top to bottom:

1. :class:`AgentConfig` -- hyperparameters.
2. Networks -- a plain MLP (tuple of ``{"w", "b"}`` layers), actor ``pi(o, g)`` and critic ``Q(o, g, a)``; the
   critic optionally with layer norms, or as two stacked critics (TD3), both off in the authors' recipe.
3. Normaliser -- running mean/std of observations and goals (baselines' ``Normalizer``).
4. :func:`init_agent`, :func:`act`, :func:`value`, :func:`update_normalizers`.
5. Losses and updates -- :func:`update_step` (one bare update), :func:`update_targets` (polyak),
   :func:`update_many` (U updates fused in one ``jax.lax.scan``).

Shapes: ``N`` / ``B`` batch, ``U`` number of fused updates, ``O`` obs dim, ``G`` goal dim, ``A`` action dim.
Randomness: only :func:`init_agent` takes a key; an update is deterministic given its batch.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from functools import partial
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import optax

from ghgg.core.checks import FieldChecks

__all__ = [
    "AgentConfig",
    "AgentHParams",
    "AgentState",
    "Normalizer",
    "TargetClip",
    "act",
    "actor_apply",
    "actor_loss",
    "critic_apply",
    "critic_loss",
    "init_agent",
    "normalize",
    "update_many",
    "update_normalizers",
    "update_step",
    "update_targets",
    "value",
]

# ----------------------------------------------------------------------------------------------------
# 1. Config
# ----------------------------------------------------------------------------------------------------


class TargetClip(enum.Enum):
    """Where the critic target is clipped to the sparse reward's return range [-1/(1-gamma), 0].

    NEXT_VALUE: y = r + gamma * clip(Q'(s', pi'(s'))), the authors' ``algorithm/ddpg.py`` (HGG and G-HGG).
    SUM: y = clip(r + gamma * Q'(s', pi'(s'))); drops the -1 reward wherever Q' > 0, so near-goal targets are
    optimistic (ghgg before 2026-12-16).
    """

    NEXT_VALUE = "next_value"
    SUM = "sum"


@dataclass(frozen=True)
class AgentConfig:
    """DDPG hyperparameters (defaults: the HGG / G-HGG authors' code)."""

    hidden_size: int = 256  # units per hidden layer, actor and critic
    hidden_layers: int = 3  # number of hidden ReLU layers, actor and critic
    actor_lr: float = 1e-3  # Adam learning rate of the actor
    critic_lr: float = 1e-3  # Adam learning rate of the critic
    gamma: float = 0.98  # discount per env step
    target_clip: TargetClip = TargetClip.NEXT_VALUE  # where the critic target meets [-1/(1-gamma), 0]
    polyak: float = 0.95  # target <- polyak * target + (1 - polyak) * online
    action_l2: float = 1.0  # weight of mean(pi(o, g)^2) in the actor loss (pi in [-1, 1])
    batch_size: int = 256  # transitions per gradient update (used by the caller when sampling)
    norm_clip: float = 5.0  # normalised inputs are clipped to [-norm_clip, norm_clip]
    norm_std_floor: float = 0.01  # normaliser std is at least this (baselines' eps)
    # N: the critic target is the λ-weighted mean of the 1..N-step relabelled returns (MHER(λ)); 1 is the one-step
    # target of the authors. The replay samples the later steps (EpisodeReplay.sample's return_steps).
    return_steps: int = 1
    return_lambda: float = 0.7  # λ: the n-step return's weight is λ^(n-1); read only when return_steps > 1
    # Layer normalisation (with a learnt scale and offset) before every hidden ReLU of the critic and its target;
    # False is the authors' plain MLP, whose checkpoints have no scale / offset arrays.
    critic_layer_norm: bool = False
    # TD3's clipped double Q: two critics (one pair of targets), each fitted to the target of the lower of the two
    # target critics; the actor follows the first, the curriculum's value is the lower. False: the authors' one.
    twin_critics: bool = False
    # TD3's target-policy smoothing: the std of the Gaussian noise, clipped to ±target_noise_clip, on the target
    # actor's action in the critic target (actions in [-1, 1]; TD3: 0.2 and 0.5); 0 is the authors' plain target.
    target_noise: float = 0.0
    target_noise_clip: float = 0.5

    def __post_init__(self) -> None:
        self.validate()

    def validate(self) -> None:
        """Raise SettingError naming the first field outside its allowed range (a target_clip string given in
        Python becomes the enum)."""
        check = FieldChecks(self, "agent")
        for name in ("hidden_size", "hidden_layers", "batch_size", "return_steps"):
            check.integer(name, minimum=1)
        for name in ("actor_lr", "critic_lr", "norm_clip", "norm_std_floor"):
            check.number(name, low=0, low_open=True)
        check.number("gamma", low=0, high=1, low_open=True, high_open=True)
        check.number("polyak", low=0, high=1, fix="e.g. agent.polyak=0.95 (1 freezes the targets)")
        check.choice("target_clip", TargetClip)
        check.number("return_lambda", low=0, high=1)
        check.number("action_l2", low=0, fix="e.g. agent.action_l2=1.0 (0 disables it)")
        check.flag("critic_layer_norm")
        check.flag("twin_critics")
        check.number("target_noise", low=0, fix="e.g. agent.target_noise=0.2 (TD3's; 0 disables it)")
        check.number("target_noise_clip", low=0, low_open=True, fix="e.g. agent.target_noise_clip=0.5 (TD3's)")

    @property
    def target_smoothing(self) -> tuple[float, float] | None:
        """(std, clip) of the target-policy smoothing noise, or None without it: `update_many`'s argument."""
        return (self.target_noise, self.target_noise_clip) if self.target_noise > 0 else None

    @property
    def q_min(self) -> float:
        """Lowest return of the sparse -1/0 reward, -1/(1-gamma) (= -50 for gamma 0.98)."""
        return -1.0 / (1.0 - self.gamma)


class AgentHParams(NamedTuple):
    """The scalar hyperparameters the jitted functions read, kept in the state as float32 arrays.

    Keeping them in the state (instead of closing over a config) lets ``act(state, ...)`` and
    ``update_many(state, ...)`` take no config argument and makes a checkpoint self-describing.
    """

    actor_lr: jax.Array  # []
    critic_lr: jax.Array  # []
    gamma: jax.Array  # []
    polyak: jax.Array  # []
    action_l2: jax.Array  # []
    norm_clip: jax.Array  # []
    norm_std_floor: jax.Array  # []
    clip_sum: jax.Array  # [] 1.0 for TargetClip.SUM, 0.0 for TargetClip.NEXT_VALUE


# ----------------------------------------------------------------------------------------------------
# 2. Networks: plain MLPs as tuples of {"w": [in, out], "b": [out]} layers
# ----------------------------------------------------------------------------------------------------

MLPParams = tuple[dict[str, jax.Array], ...]

_LAYER_NORM_EPS = 1e-5


def _init_mlp(key: jax.Array, sizes: list[int], *, layer_norm: bool = False) -> MLPParams:
    """Glorot-uniform weights and zero biases (TF's dense default, as in the authors' code); with layer_norm,
    every hidden layer also holds a layer norm's scale (ones) and offset (zeros)."""
    keys = jax.random.split(key, len(sizes) - 1)
    layers = []
    for i, (k, n_in, n_out) in enumerate(zip(keys, sizes[:-1], sizes[1:])):
        limit = np.sqrt(6.0 / (n_in + n_out))
        w = jax.random.uniform(k, (n_in, n_out), jnp.float32, -limit, limit)
        layer = {"w": w, "b": jnp.zeros((n_out,), jnp.float32)}
        if layer_norm and i < len(sizes) - 2:
            layer |= {"scale": jnp.ones((n_out,), jnp.float32), "offset": jnp.zeros((n_out,), jnp.float32)}
        layers.append(layer)
    return tuple(layers)


def _dense(layer: dict[str, jax.Array], x: jax.Array) -> jax.Array:
    """x @ w + b; for stacked networks (w [E, in, out], b [E, out]) every one of the E on x [N, in] or on its own
    x [E, N, in], giving [E, N, out]."""
    if layer["w"].ndim == 2:
        return x @ layer["w"] + layer["b"]
    spec = "ni,eio->eno" if x.ndim == 2 else "eni,eio->eno"  # the first layer's input is shared
    return jnp.einsum(spec, x, layer["w"]) + layer["b"][:, None, :]


def _mlp(params: MLPParams, x: jax.Array) -> jax.Array:
    """ReLU on every hidden layer (after a layer norm where the layer has a scale), linear output.
    x: [N, in] -> [N, out], or [E, N, out] for E stacked networks (`_stack`)."""
    for layer in params[:-1]:
        x = _dense(layer, x)
        if "scale" in layer:  # the params' structure, fixed when jitted: no branch at run time
            mean = jnp.mean(x, axis=-1, keepdims=True)
            var = jnp.var(x, axis=-1, keepdims=True)
            scale, offset = layer["scale"], layer["offset"]
            if scale.ndim == 2:  # stacked: [E, out] -> [E, 1, out]
                scale, offset = scale[:, None, :], offset[:, None, :]
            x = (x - mean) * jax.lax.rsqrt(var + _LAYER_NORM_EPS) * scale + offset
        x = jax.nn.relu(x)
    return _dense(params[-1], x)


def _stack(networks: list[MLPParams]) -> MLPParams:
    """E networks of one shape as one, each array with a leading axis E."""
    return jax.tree_util.tree_map(lambda *leaves: jnp.stack(leaves), *networks)


def actor_apply(params: MLPParams, obs_n: jax.Array, goal_n: jax.Array) -> jax.Array:
    """pi(o, g) = tanh(MLP(o ⊕ g)) on *normalised* inputs. [N, O], [N, G] -> [N, A] in [-1, 1]."""
    return jnp.tanh(_mlp(params, jnp.concatenate([obs_n, goal_n], axis=-1)))


def critic_apply(params: MLPParams, obs_n: jax.Array, goal_n: jax.Array, action: jax.Array) -> jax.Array:
    """Q(o, g, a) = MLP(o ⊕ g ⊕ a) on normalised o, g and raw a in [-1, 1]. -> [N], or [2, N] for twin critics."""
    return _mlp(params, jnp.concatenate([obs_n, goal_n, action], axis=-1))[..., 0]


def _lower_q(params: MLPParams, obs_n: jax.Array, goal_n: jax.Array, action: jax.Array) -> jax.Array:
    """Q(o, g, a) [N], the lower of the two for twin critics (TD3's clipped double Q)."""
    q = critic_apply(params, obs_n, goal_n, action)
    return q if q.ndim == 1 else jnp.min(q, axis=0)


def _twin(params: MLPParams) -> bool:
    return params[0]["w"].ndim == 3


# ----------------------------------------------------------------------------------------------------
# 3. Running normaliser (baselines' Normalizer: statistics over all data ever seen)
# ----------------------------------------------------------------------------------------------------


class Normalizer(NamedTuple):
    """Running per-dimension statistics. mean = total / count, std = sqrt(max(floor², total_sq/count - mean²)).

    Sums are float32. Each update adds one batch sum (itself a float32 tree reduction), so the
    rounding error grows with the number of *updates* (~1e4 per run), not the number of samples.
    """

    count: jax.Array  # [] number of rows seen
    total: jax.Array  # [D] sum of rows
    total_sq: jax.Array  # [D] sum of squared rows
    mean: jax.Array  # [D]
    std: jax.Array  # [D]


def _init_normalizer(dim: int) -> Normalizer:
    """Empty statistics: mean 0, std 1 (identity normalisation until data arrives)."""
    zeros = jnp.zeros((dim,), jnp.float32)
    return Normalizer(jnp.zeros((), jnp.float32), zeros, zeros, zeros, jnp.ones((dim,), jnp.float32))


def _update_normalizer(norm: Normalizer, x: jax.Array, std_floor: jax.Array) -> Normalizer:
    """Add rows x: [B, D] to the running sums and recompute mean and std."""
    x = x.astype(jnp.float32)
    count = norm.count + x.shape[0]
    total = norm.total + jnp.sum(x, axis=0)
    total_sq = norm.total_sq + jnp.sum(jnp.square(x), axis=0)
    mean = total / count
    std = jnp.sqrt(jnp.maximum(jnp.square(std_floor), total_sq / count - jnp.square(mean)))
    return Normalizer(count, total, total_sq, mean, std)


def normalize(norm: Normalizer, x: jax.Array, clip: jax.Array) -> jax.Array:
    """clip((x - mean) / std, -clip, clip). x: [N, D] -> [N, D]."""
    return jnp.clip((x - norm.mean) / norm.std, -clip, clip)


# ----------------------------------------------------------------------------------------------------
# 4. State, init, acting
# ----------------------------------------------------------------------------------------------------


class AgentState(NamedTuple):
    """Everything DDPG learns or needs, as a pytree of float32 arrays (plus optax's int32 step counts)."""

    actor_params: MLPParams  # (O+G) -> hidden... -> A
    critic_params: MLPParams  # (O+G+A) -> hidden... -> 1
    target_actor_params: MLPParams  # polyak average of actor_params
    target_critic_params: MLPParams  # polyak average of critic_params
    actor_opt_state: Any  # optax.scale_by_adam state (count, mu, nu)
    critic_opt_state: Any  # optax.scale_by_adam state (count, mu, nu)
    obs_normalizer: Normalizer  # D = O
    goal_normalizer: Normalizer  # D = G
    hparams: AgentHParams  # scalar hyperparameters from AgentConfig


# Adam's direction only (b1 0.9, b2 0.999, eps 1e-8, as tf.train.AdamOptimizer); the step is
# params - lr * direction with lr read from state.hparams, so the transformation itself is stateless config.
_ADAM = optax.scale_by_adam()


def init_agent(key: jax.Array, obs_dim: int, goal_dim: int, action_dim: int, config: AgentConfig) -> AgentState:
    """Fresh networks (targets = copies of the online networks), Adam states and empty normalisers.

    Args:
      key: a ``jax.random`` key; split once into actor and critic keys.
      obs_dim, goal_dim, action_dim: O, G, A (e.g. 25, 3, 4 for the Fetch scenes).
      config: hyperparameters; validated on construction.

    Returns:
      AgentState. Its pytree structure and leaf shapes depend only on (O, G, A, hidden_size, hidden_layers,
      critic_layer_norm, twin_critics: each critic array then has a leading axis of 2), so ``init_agent`` with the
      same arguments is a valid template for restoring a checkpoint.
    """
    for name, v in (("obs_dim", obs_dim), ("goal_dim", goal_dim), ("action_dim", action_dim)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
            raise ValueError(f"init_agent: expected {name} to be an integer >= 1, found {v!r}.")
    if not isinstance(config, AgentConfig):
        raise TypeError(f"init_agent: expected config to be an AgentConfig, found {type(config).__name__}.")
    k_actor, k_critic = jax.random.split(key)
    hidden = [config.hidden_size] * config.hidden_layers
    actor = _init_mlp(k_actor, [obs_dim + goal_dim, *hidden, action_dim])
    critic_sizes = [obs_dim + goal_dim + action_dim, *hidden, 1]
    if config.twin_critics:
        critic = _stack([_init_mlp(k, critic_sizes, layer_norm=config.critic_layer_norm)
                         for k in jax.random.split(k_critic)])
    else:
        critic = _init_mlp(k_critic, critic_sizes, layer_norm=config.critic_layer_norm)
    f32 = lambda v: jnp.asarray(v, jnp.float32)  # noqa: E731
    hparams = AgentHParams(
        actor_lr=f32(config.actor_lr),
        critic_lr=f32(config.critic_lr),
        gamma=f32(config.gamma),
        polyak=f32(config.polyak),
        action_l2=f32(config.action_l2),
        norm_clip=f32(config.norm_clip),
        norm_std_floor=f32(config.norm_std_floor),
        clip_sum=f32(config.target_clip is TargetClip.SUM),
    )
    copy = partial(jax.tree_util.tree_map, jnp.array)  # distinct buffers for the targets
    return AgentState(
        actor_params=actor,
        critic_params=critic,
        target_actor_params=copy(actor),
        target_critic_params=copy(critic),
        actor_opt_state=_ADAM.init(actor),
        critic_opt_state=_ADAM.init(critic),
        obs_normalizer=_init_normalizer(obs_dim),
        goal_normalizer=_init_normalizer(goal_dim),
        hparams=hparams,
    )


def _norm_inputs(state: AgentState, obs: jax.Array, goal: jax.Array) -> tuple[jax.Array, jax.Array]:
    clip = state.hparams.norm_clip
    obs_n = normalize(state.obs_normalizer, jnp.asarray(obs, jnp.float32), clip)
    goal_n = normalize(state.goal_normalizer, jnp.asarray(goal, jnp.float32), clip)
    return obs_n, goal_n


@jax.jit
def act(state: AgentState, obs: jax.Array, goal: jax.Array) -> jax.Array:
    """Deterministic policy pi(o, g). obs [N, O], goal [N, G] -> actions [N, A] in [-1, 1].

    Exploration noise (random actions, Gaussian noise) is the caller's job, with its own randomness.
    """
    obs_n, goal_n = _norm_inputs(state, obs, goal)
    return actor_apply(state.actor_params, obs_n, goal_n)


@jax.jit
def value(state: AgentState, obs: jax.Array, goal: jax.Array) -> jax.Array:
    """V(o, g) = Q(o, g, pi(o, g)) clipped to [-1/(1-gamma), 0], the lower Q of twin critics. obs [N, O],
    goal [N, G] -> [N].

    HGG's curriculum calls this once per iteration on every (initial state, trajectory point) pair.
    """
    obs_n, goal_n = _norm_inputs(state, obs, goal)
    q = _lower_q(state.critic_params, obs_n, goal_n, actor_apply(state.actor_params, obs_n, goal_n))
    return jnp.clip(q, -1.0 / (1.0 - state.hparams.gamma), 0.0)


@jax.jit
def update_normalizers(state: AgentState, obs: jax.Array, goal: jax.Array) -> AgentState:
    """Add obs [B, O] and goal [B, G] rows to the running statistics; returns the new state."""
    floor = state.hparams.norm_std_floor
    return state._replace(
        obs_normalizer=_update_normalizer(state.obs_normalizer, obs, floor),
        goal_normalizer=_update_normalizer(state.goal_normalizer, goal, floor),
    )


# ----------------------------------------------------------------------------------------------------
# 5. Losses and updates
# ----------------------------------------------------------------------------------------------------

BATCH_KEYS = ("obs", "goal", "action", "reward", "next_obs")


def critic_loss(
    critic_params: MLPParams, state: AgentState, batch: dict[str, jax.Array],
    target_smoothing: tuple[float, float] | None = None,
) -> tuple[jax.Array, jax.Array]:
    """Critic TD loss on one batch (obs [B, O], goal [B, G], action [B, A], reward [B], next_obs [B, O]).

    y = r + gamma * clip(Q_targ(o', g, pi_targ(o', g)), -1/(1-gamma), 0) (the authors'), or with
    TargetClip.SUM y = clip(r + gamma * Q_targ(...), -1/(1-gamma), 0); no terminal mask (Fetch episodes only
    time out), stop-gradient; loss = mean((Q(o, g, a) - y)^2). Twin critics: Q_targ is the lower of the two target
    critics and the loss the sum of both critics' losses. target_smoothing (std, clip): pi_targ(o', g) plus
    clip(N(0, std²), ±clip), clipped to [-1, 1] (TD3), with noise drawn from the critic optimiser's step count.

    Returns (loss [], mean Q(o, g, a) on the batch actions []).
    """
    obs_n, goal_n = _norm_inputs(state, batch["obs"], batch["goal"])
    if "return_weights" in batch:
        y = _lambda_return_target(state, batch, goal_n, target_smoothing)
    else:
        hp = state.hparams
        next_obs_n, _ = _norm_inputs(state, batch["next_obs"], batch["goal"])
        next_action = _target_action(state, next_obs_n, goal_n, target_smoothing)
        q_next = _lower_q(state.target_critic_params, next_obs_n, goal_n, next_action)
        q_min = -1.0 / (1.0 - hp.gamma)
        reward = jnp.asarray(batch["reward"], jnp.float32)
        y_next_value = reward + hp.gamma * jnp.clip(q_next, q_min, 0.0)
        y_sum = jnp.clip(reward + hp.gamma * q_next, q_min, 0.0)
        y = jax.lax.stop_gradient(jnp.where(hp.clip_sum > 0.5, y_sum, y_next_value))
    q = critic_apply(critic_params, obs_n, goal_n, jnp.asarray(batch["action"], jnp.float32))
    if _twin(critic_params):  # q [2, B]
        return jnp.sum(jnp.mean(jnp.square(q - y), axis=1)), jnp.mean(q)
    return jnp.mean(jnp.square(q - y)), jnp.mean(q)


def _target_action(state: AgentState, next_obs_n: jax.Array, goal_n: jax.Array,
                   target_smoothing: tuple[float, float] | None) -> jax.Array:
    """pi_targ(o', g) [N, A], with TD3's clipped noise when target_smoothing (std, clip) is given. The noise's key
    is the critic optimiser's step count, which the checkpoint holds: a resumed run draws the same noise."""
    action = actor_apply(state.target_actor_params, next_obs_n, goal_n)
    if target_smoothing is None:
        return action
    std, clip = target_smoothing
    key = jax.random.fold_in(jax.random.key(0), state.critic_opt_state.count)
    noise = jnp.clip(std * jax.random.normal(key, action.shape, action.dtype), -clip, clip)
    return jnp.clip(action + noise, -1.0, 1.0)


def _lambda_return_target(state: AgentState, batch: dict[str, jax.Array], goal_n: jax.Array,
                          target_smoothing: tuple[float, float] | None = None) -> jax.Array:
    """MHER(λ)'s critic target: the λ-weighted mean over n = 1..N of the n-step relabelled returns
    y_n = r_t + γ r_{t+1} + ... + γ^(n-1) r_{t+n-1} + γ^n clip(Q_targ(o_{t+n}, g, pi_targ(o_{t+n}, g))),
    with reward [B, N], next_obs [B, N, O] and return_weights [B, N] (rows summing to 1) from
    ``EpisodeReplay.sample(..., return_steps=N)``. The target clip is applied as for the one-step target. -> [B].
    """
    hp = state.hparams
    reward = jnp.asarray(batch["reward"], jnp.float32)  # [B, N]
    n_steps = reward.shape[1]
    next_obs = jnp.asarray(batch["next_obs"], jnp.float32)  # [B, N, O]
    goal_rep = jnp.repeat(jnp.asarray(batch["goal"], jnp.float32), n_steps, axis=0)  # [B*N, G]
    next_obs_n, goal_rep_n = _norm_inputs(state, next_obs.reshape(-1, next_obs.shape[-1]), goal_rep)
    next_action = _target_action(state, next_obs_n, goal_rep_n, target_smoothing)
    q_next = _lower_q(state.target_critic_params, next_obs_n, goal_rep_n, next_action).reshape(reward.shape)
    discounts = hp.gamma ** jnp.arange(n_steps, dtype=jnp.float32)  # γ^0 .. γ^(N-1)
    returns = jnp.cumsum(reward * discounts, axis=1)  # [B, N]: the rewards of the 1..N-step returns
    bootstrap = hp.gamma * discounts  # γ^1 .. γ^N
    q_min = -1.0 / (1.0 - hp.gamma)
    y_next_value = returns + bootstrap * jnp.clip(q_next, q_min, 0.0)
    y_sum = jnp.clip(returns + bootstrap * q_next, q_min, 0.0)
    y_n = jnp.where(hp.clip_sum > 0.5, y_sum, y_next_value)  # [B, N]
    return jax.lax.stop_gradient(jnp.sum(jnp.asarray(batch["return_weights"], jnp.float32) * y_n, axis=1))


def actor_loss(actor_params: MLPParams, state: AgentState, batch: dict[str, jax.Array]) -> jax.Array:
    """Actor loss -mean(Q(o, g, pi(o, g))) + action_l2 * mean(pi(o, g)^2), with the critic in ``state`` (the first
    of twin critics, as TD3). -> []."""
    obs_n, goal_n = _norm_inputs(state, batch["obs"], batch["goal"])
    pi = actor_apply(actor_params, obs_n, goal_n)
    q_pi = critic_apply(state.critic_params, obs_n, goal_n, pi)
    if _twin(state.critic_params):
        q_pi = q_pi[0]
    return -jnp.mean(q_pi) + state.hparams.action_l2 * jnp.mean(jnp.square(pi))


def _update(state: AgentState, batch: dict[str, jax.Array], target_smoothing: tuple[float, float] | None = None
            ) -> tuple[AgentState, dict[str, jax.Array]]:
    """One Adam step for critic and actor. Both gradients are taken at the *pre-update* parameters
    (the actor's loss uses the critic before this step), as the authors' code runs both train ops at once.
    """
    (c_loss, q_mean), critic_grads = jax.value_and_grad(critic_loss, has_aux=True)(
        state.critic_params, state, batch, target_smoothing)
    a_loss, actor_grads = jax.value_and_grad(actor_loss)(state.actor_params, state, batch)

    critic_dir, critic_opt_state = _ADAM.update(critic_grads, state.critic_opt_state)
    actor_dir, actor_opt_state = _ADAM.update(actor_grads, state.actor_opt_state)
    step = lambda p, d, lr: jax.tree_util.tree_map(lambda p_, d_: p_ - lr * d_, p, d)  # noqa: E731
    new_state = state._replace(
        critic_params=step(state.critic_params, critic_dir, state.hparams.critic_lr),
        actor_params=step(state.actor_params, actor_dir, state.hparams.actor_lr),
        critic_opt_state=critic_opt_state,
        actor_opt_state=actor_opt_state,
    )
    return new_state, {"critic_loss": c_loss, "actor_loss": a_loss, "q_mean": q_mean}


def _polyak(state: AgentState) -> AgentState:
    """target <- polyak * target + (1 - polyak) * online, for actor and critic."""
    p = state.hparams.polyak
    mix = lambda t, o: p * t + (1.0 - p) * o  # noqa: E731
    return state._replace(
        target_actor_params=jax.tree_util.tree_map(mix, state.target_actor_params, state.actor_params),
        target_critic_params=jax.tree_util.tree_map(mix, state.target_critic_params, state.critic_params),
    )


@jax.jit
def update_targets(state: AgentState) -> AgentState:
    """target <- polyak * target + (1 - polyak) * online, for actor and critic (jitted)."""
    return _polyak(state)


def _check_batch(batch: dict[str, Any], state: AgentState, lead: tuple[str, ...], fn: str) -> None:
    """Validate keys and shapes of a batch dict; lead names the leading axes, e.g. ("U", "B")."""
    multi_step = isinstance(batch, dict) and "return_weights" in batch
    keys = (*BATCH_KEYS, "return_weights") if multi_step else BATCH_KEYS
    if not isinstance(batch, dict) or set(batch) != set(keys):
        found = sorted(batch) if isinstance(batch, dict) else type(batch).__name__
        raise ValueError(f"{fn}: expected a dict with keys {list(BATCH_KEYS)} (and return_weights for a "
                         f"multi-step target), found {found}.")
    O = state.obs_normalizer.mean.shape[0]  # noqa: E741,N806
    G = state.goal_normalizer.mean.shape[0]  # noqa: N806
    A = state.actor_params[-1]["b"].shape[0]  # noqa: N806
    reward_shape = np.shape(batch["reward"])
    if len(reward_shape) != len(lead) + multi_step:
        raise ValueError(
            f"{fn}: expected batch['reward'] of shape {list(lead)}{' + [N]' if multi_step else ''}, found "
            f"{reward_shape}. Fix: pass one reward per transition{' and step' if multi_step else ' (no trailing axis)'}."
        )
    lead_shape, steps = reward_shape[:len(lead)], reward_shape[len(lead):]  # steps: (N,) or ()
    expected = {"obs": (O,), "goal": (G,), "action": (A,), "reward": steps, "next_obs": (*steps, O)}
    if multi_step:
        expected["return_weights"] = steps
    for k, tail in expected.items():
        if np.shape(batch[k]) != lead_shape + tail:
            raise ValueError(
                f"{fn}: expected batch[{k!r}] of shape {lead_shape + tail} ({list(lead)} + {list(tail)}), "
                f"found {np.shape(batch[k])}."
            )


_update_step_jit = jax.jit(_update, static_argnames=("target_smoothing",))


def update_step(state: AgentState, batch: dict[str, jax.Array], *,
                target_smoothing: tuple[float, float] | None = None) -> tuple[AgentState, dict[str, jax.Array]]:
    """One bare jitted DDPG update, *without* a target update (for tests and overhead benchmarks).

    Args:
      batch: obs [B, O], goal [B, G], action [B, A], reward [B], next_obs [B, O].
      target_smoothing: (std, clip) of TD3's target-policy noise (`AgentConfig.target_smoothing`), or None.

    Returns:
      (new state, {"critic_loss": [], "actor_loss": [], "q_mean": []}).
    """
    _check_batch(batch, state, ("B",), "update_step")
    return _update_step_jit(state, batch, target_smoothing=target_smoothing)


@partial(jax.jit, static_argnames=("target_update_every", "target_smoothing"))
def _update_many_jit(state: AgentState, batches: dict[str, jax.Array], target_update_every: int,
                     target_smoothing: tuple[float, float] | None):
    def body(s: AgentState, xs):
        i, batch = xs
        s, metrics = _update(s, batch, target_smoothing)
        # Updates are numbered 1..U within the call: the targets move after update k, 2k, 3k, ...
        s = jax.lax.cond((i + 1) % target_update_every == 0, _polyak, lambda s_: s_, s)
        return s, metrics

    n_updates = batches["reward"].shape[0]
    state, metrics = jax.lax.scan(body, state, (jnp.arange(n_updates), batches))
    return state, jax.tree_util.tree_map(jnp.mean, metrics)


def update_many(
    state: AgentState, batches: dict[str, jax.Array], *, target_update_every: int,
    target_smoothing: tuple[float, float] | None = None,
) -> tuple[AgentState, dict[str, jax.Array]]:
    """U DDPG updates fused in one ``jax.lax.scan``, with a polyak target update after every
    ``target_update_every``-th update (updates numbered from 1 within this call).

    Authors' schedule: 20 updates per episode, targets once per episode, i.e. per iteration of 50
    episodes ``update_many(state, batches_U1000, target_update_every=20)``.

    Args:
      batches: obs [U, B, O], goal [U, B, G], action [U, B, A], reward [U, B], next_obs [U, B, O].
      target_update_every: static int >= 1 (each distinct value compiles once). If it does not divide U,
        the last U mod k updates are not followed by a target update in this call.
      target_smoothing: (std, clip) of TD3's target-policy noise (`AgentConfig.target_smoothing`), or None for
        the authors' plain target; static, like target_update_every.

    Returns:
      (new state, metrics) with the means over the U updates of critic_loss, actor_loss, q_mean.

    Raises:
      ValueError: on missing keys, inconsistent shapes or target_update_every < 1.
    """
    if isinstance(target_update_every, bool) or not isinstance(target_update_every, (int, np.integer)) or (
        target_update_every < 1
    ):
        raise ValueError(
            f"update_many: expected target_update_every to be an integer >= 1, found {target_update_every!r}. "
            f"Fix: pass the number of updates per episode, e.g. target_update_every=20."
        )
    _check_batch(batches, state, ("U", "B"), "update_many")
    return _update_many_jit(state, batches, int(target_update_every), target_smoothing)
