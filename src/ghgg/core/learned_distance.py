"""A distance between object positions learned from the agent's own trajectories, for HGG's matching.

G-HGG's graph distance needs the scene's obstacle boxes. `LearnedDistance` needs none: it learns, from the achieved
trajectories the curriculum keeps, how far the object has to travel from one position to another. Every pair of
points (τ(i), τ(j)), i < j, of one trajectory gives an upper bound on that distance, the length of the path the
object took between them,

    ℓ(i, j) = Σ_{t=i}^{j-1} ‖τ(t+1) − τ(t)‖,

and the shortest such path is what the graph measures (a geodesic around the obstacles). The model is a metric
embedding: d(x, y) = ‖φ(x) − φ(y)‖ with φ an MLP from R³ to R^k, fitted to ℓ by expectile regression with a low
expectile, so that it leans towards the shortest of the paths seen rather than their mean. Being a metric, d obeys
the triangle inequality, which lets it compose the short paths of the data into long ones: a target that no
trajectory has reached yet still gets a distance through the points between. Its unit is the metre, like the
Euclidean and graph distances, so c, L and max_dis keep their meaning in HGG's cost.

The model trains for `updates` Adam steps on pairs drawn from the pool before each matching (`fit`); its parameters,
Adam moments and step count are plain arrays (`state_dict`), saved with the curriculum, so a resumed run continues
bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
import optax

from ghgg.core.checks import FieldChecks

__all__ = ["LearnedDistance", "LearnedDistanceConfig", "path_lengths"]


@dataclass(frozen=True)
class LearnedDistanceConfig:
    """The learned distance's model and its training (ghgg's choices; there is no paper default)."""

    embedding_size: int = 16  # k: dimension of φ(x)
    hidden_size: int = 128  # units per hidden layer of φ
    hidden_layers: int = 2  # hidden ReLU layers of φ
    learning_rate: float = 1e-3  # Adam
    updates: int = 100  # Adam steps before each matching
    batch_size: int = 512  # trajectory point pairs per step
    expectile: float = 0.1  # < 0.5 leans towards the shortest path seen between two points

    def __post_init__(self) -> None:
        check = FieldChecks(self, "curriculum.learned_distance")
        for name in ("embedding_size", "hidden_size", "hidden_layers", "updates", "batch_size"):
            check.integer(name, minimum=1)
        check.number("learning_rate", low=0, low_open=True)
        check.number("expectile", low=0, high=1, low_open=True, high_open=True)


class _Model(NamedTuple):
    """Everything the distance learns, as float32 / int32 arrays (Adam's moments included)."""

    params: tuple[dict[str, jax.Array], ...]
    opt_state: tuple
    center: jax.Array  # [3] inputs are (x - center) / scale, from the first trajectories it is fitted on
    scale: jax.Array  # [3]
    fitted: jax.Array  # [] 1 once `center` and `scale` are set


_ADAM_SCALE = optax.scale_by_adam()


def path_lengths(trajectories: np.ndarray) -> np.ndarray:
    """Cumulative path length [P, T+1] of trajectories [P, T+1, 3]: entry t is the length travelled up to τ(t)."""
    steps = np.linalg.norm(np.diff(trajectories, axis=1), axis=-1)
    return np.concatenate([np.zeros((len(trajectories), 1)), np.cumsum(steps, axis=1)], axis=1)


def _embed(model: _Model, points: jax.Array) -> jax.Array:
    x = (points - model.center) / model.scale
    for layer in model.params[:-1]:
        x = jax.nn.relu(x @ layer["w"] + layer["b"])
    return x @ model.params[-1]["w"] + model.params[-1]["b"]


@jax.jit
def _embed_jit(model: _Model, points: jax.Array) -> jax.Array:
    return _embed(model, points)


def _loss(params, model: _Model, start: jax.Array, end: jax.Array, length: jax.Array, expectile: float) -> jax.Array:
    model = model._replace(params=params)
    gap = _embed(model, start) - _embed(model, end)
    predicted = jnp.sqrt(jnp.sum(jnp.square(gap), axis=-1) + 1e-12)  # differentiable where start == end
    error = length - predicted
    weight = jnp.where(error < 0, 1.0 - expectile, expectile)  # over-estimates weigh more: lean to the shortest
    return jnp.mean(weight * jnp.square(error))


@partial(jax.jit, static_argnames=("expectile",))
def _train(model: _Model, start: jax.Array, end: jax.Array, length: jax.Array, learning_rate: jax.Array,
           expectile: float) -> tuple[_Model, jax.Array]:
    """Adam steps over batches start, end [U, B, 3] and path lengths [U, B]; returns the model and the mean loss."""

    def step(model: _Model, batch):
        loss, grads = jax.value_and_grad(_loss)(model.params, model, *batch, expectile)
        direction, opt_state = _ADAM_SCALE.update(grads, model.opt_state)
        params = jax.tree_util.tree_map(lambda p, d: p - learning_rate * d, model.params, direction)
        return model._replace(params=params, opt_state=opt_state), loss

    model, losses = jax.lax.scan(step, model, (start, end, length))
    return model, jnp.mean(losses)


class LearnedDistance:
    """HGG's Metric learned from trajectories: `fit` before each matching, then `distance` like the others."""

    def __init__(self, config: LearnedDistanceConfig, seed: int) -> None:
        self.config = config
        sizes = [3, *[config.hidden_size] * config.hidden_layers, config.embedding_size]
        keys = jax.random.split(jax.random.key(seed), len(sizes) - 1)
        params = []
        for key, n_in, n_out in zip(keys, sizes[:-1], sizes[1:]):
            limit = np.sqrt(6.0 / (n_in + n_out))
            params.append({"w": jax.random.uniform(key, (n_in, n_out), jnp.float32, -limit, limit),
                           "b": jnp.zeros((n_out,), jnp.float32)})
        params = tuple(params)
        self.model = _Model(params, _ADAM_SCALE.init(params), jnp.zeros(3, jnp.float32), jnp.ones(3, jnp.float32),
                            jnp.zeros((), jnp.float32))
        self.last_loss = float("nan")

    def fit(self, trajectories: np.ndarray, rng: np.random.Generator) -> float:
        """`updates` Adam steps on point pairs of trajectories [P, T+1, 3] (pairs i < j of one trajectory, their
        path length the target); returns the mean loss. The first call also fixes the inputs' normalisation."""
        config = self.config
        trajectories = np.asarray(trajectories, np.float32)
        if not self.fitted:
            points = trajectories.reshape(-1, 3)
            self.model = self.model._replace(center=jnp.asarray(points.mean(axis=0)),
                                             scale=jnp.asarray(np.maximum(points.std(axis=0), 0.01)),
                                             fitted=jnp.ones((), jnp.float32))
        lengths = path_lengths(trajectories)
        n_points = trajectories.shape[1]
        n = config.updates * config.batch_size
        which = rng.integers(0, len(trajectories), size=n)
        first, second = rng.integers(0, n_points, size=(2, n))
        start, end = np.minimum(first, second), np.maximum(first, second)
        shape = (config.updates, config.batch_size)
        self.model, loss = _train(
            self.model, jnp.asarray(trajectories[which, start].reshape(*shape, 3)),
            jnp.asarray(trajectories[which, end].reshape(*shape, 3)),
            jnp.asarray((lengths[which, end] - lengths[which, start]).reshape(shape), jnp.float32),
            jnp.float32(config.learning_rate), float(config.expectile))
        self.last_loss = float(loss)
        return self.last_loss

    @property
    def fitted(self) -> bool:
        """Whether `fit` has run (before, the distance is that of the random initial embedding)."""
        return bool(self.model.fitted)

    def distance(self, points: np.ndarray, targets: np.ndarray) -> np.ndarray:
        """points[..., 3], targets[K, 3] -> learned distances [..., K] (metres)."""
        points = np.asarray(points, np.float32)
        embedded = np.asarray(_embed_jit(self.model, jnp.asarray(points.reshape(-1, 3))))
        embedded_targets = np.asarray(_embed_jit(self.model, jnp.asarray(np.asarray(targets, np.float32))))
        # ‖a − b‖² = ‖a‖² + ‖b‖² − 2 a·b: one matrix product instead of a [N, K, k] difference array
        squared = (np.sum(embedded**2, axis=1)[:, None] + np.sum(embedded_targets**2, axis=1)[None]
                   - 2.0 * embedded @ embedded_targets.T)
        return np.sqrt(np.maximum(squared, 0.0)).reshape(*points.shape[:-1], len(embedded_targets))

    def state_dict(self) -> dict[str, np.ndarray]:
        leaves, _ = jax.tree_util.tree_flatten(self.model)
        return {f"leaf_{i:03d}": np.asarray(leaf) for i, leaf in enumerate(leaves)}

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        leaves, treedef = jax.tree_util.tree_flatten(self.model)
        if len(state) != len(leaves):
            raise ValueError(f"learned distance: expected {len(leaves)} arrays, found {len(state)}")
        restored = []
        for i, leaf in enumerate(leaves):
            value = state[f"leaf_{i:03d}"]
            if value.shape != leaf.shape or value.dtype != leaf.dtype:
                raise ValueError(f"learned distance: array {i} expected {leaf.shape} {leaf.dtype}, found "
                                 f"{value.shape} {value.dtype}")
            restored.append(jnp.asarray(value))
        self.model = jax.tree_util.tree_unflatten(treedef, restored)
