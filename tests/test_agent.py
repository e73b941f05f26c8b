"""Reference tests for ghgg.core.agent: DDPG losses and updates, the fused scan, normalisers, config checks."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from ghgg.core.agent import (
    AgentConfig,
    AgentState,
    TargetClip,
    act,
    actor_apply,
    actor_loss,
    critic_apply,
    critic_loss,
    init_agent,
    normalize,
    update_many,
    update_normalizers,
    update_step,
    update_targets,
    value,
)

O, G, A = 7, 3, 4  # small dims keep compile times short: tests/conftest.py's AGENT_DIMS
CONFIG = AgentConfig(hidden_size=64, batch_size=32)  # and AGENT_CONFIG


def make_batch(rng: np.random.Generator, *lead: int) -> dict[str, np.ndarray]:
    return {
        "obs": rng.normal(size=(*lead, O)).astype(np.float32),
        "goal": rng.normal(size=(*lead, G)).astype(np.float32),
        "action": rng.uniform(-1, 1, size=(*lead, A)).astype(np.float32),
        "reward": -(rng.random(lead) < 0.5).astype(np.float32),
        "next_obs": rng.normal(size=(*lead, O)).astype(np.float32),
    }


def repeated(batch: dict[str, np.ndarray], times: int) -> dict[str, np.ndarray]:
    """The same batch `times` times: [times, B, ...], the layout update_many takes."""
    return {k: np.broadcast_to(v, (times, *v.shape)).copy() for k, v in batch.items()}


def fit_one_batch(state: AgentState, batch: dict[str, np.ndarray], times: int):
    """`times` updates on one batch with the targets frozen (target_update_every > times), so the regression target
    is fixed: (critic loss before, after, the new state, the update's metrics)."""
    before, _ = critic_loss(state.critic_params, state, batch)
    new, metrics = update_many(state, repeated(batch, times), target_update_every=1000)
    after, _ = critic_loss(new.critic_params, new, batch)
    return float(before), float(after), new, metrics


@pytest.fixture(scope="module")
def state(agent_state) -> AgentState:
    """The session's agent (tests/conftest.py): init_agent(key 0) of O, G, A and CONFIG, with non-trivial
    normalisers so every code path sees them."""
    template = init_agent(jax.random.key(1), O, G, A, CONFIG)
    assert jax.tree_util.tree_structure(agent_state) == jax.tree_util.tree_structure(template)
    assert [np.shape(x) for x in leaves(agent_state)] == [np.shape(x) for x in leaves(template)]
    return agent_state


def leaves(tree) -> list[np.ndarray]:
    return [np.asarray(x) for x in jax.tree_util.tree_leaves(tree)]


def assert_trees_close(a, b, **kw) -> None:
    pa, la = zip(*jax.tree_util.tree_flatten_with_path(a)[0])
    pb, lb = zip(*jax.tree_util.tree_flatten_with_path(b)[0])
    assert pa == pb
    for path, x, y in zip(pa, la, lb):
        np.testing.assert_allclose(np.asarray(x), np.asarray(y), err_msg=jax.tree_util.keystr(path), **kw)


# --------------------------------------------------------------------------------------------------
# State layout
# --------------------------------------------------------------------------------------------------


def test_state_is_a_pure_float32_array_pytree_and_round_trips_through_npz(state, tmp_path):
    flat, _ = jax.tree_util.tree_flatten_with_path(state)
    for path, leaf in flat:
        assert isinstance(leaf, jax.Array), jax.tree_util.keystr(path)
        # optax's Adam step counter is int32; everything else float32.
        assert leaf.dtype == jnp.float32 or (leaf.dtype == jnp.int32 and "count" in jax.tree_util.keystr(path))
    # Checkpoint the way the trainer does: keystr -> array in an npz, restored into a fresh template.
    np.savez(tmp_path / "agent.npz", **{jax.tree_util.keystr(p): np.asarray(x) for p, x in flat})
    template = init_agent(jax.random.key(123), O, G, A, CONFIG)
    t_flat, treedef = jax.tree_util.tree_flatten_with_path(template)
    with np.load(tmp_path / "agent.npz", allow_pickle=False) as f:
        restored = jax.tree_util.tree_unflatten(treedef, [jnp.asarray(f[jax.tree_util.keystr(p)]) for p, _ in t_flat])
    assert_trees_close(restored, state, rtol=0, atol=0)
    obs, goal = np.ones((3, O), np.float32), np.ones((3, G), np.float32)
    np.testing.assert_array_equal(act(restored, obs, goal), act(state, obs, goal))


def test_init_shapes_and_targets_equal_online():
    s = init_agent(jax.random.key(1), 25, 3, 4, AgentConfig())
    assert [layer["w"].shape for layer in s.actor_params] == [(28, 256), (256, 256), (256, 256), (256, 4)]
    assert [layer["w"].shape for layer in s.critic_params] == [(32, 256), (256, 256), (256, 256), (256, 1)]
    assert_trees_close(s.target_actor_params, s.actor_params, rtol=0, atol=0)
    assert_trees_close(s.target_critic_params, s.critic_params, rtol=0, atol=0)
    other = init_agent(jax.random.key(2), 25, 3, 4, AgentConfig())
    assert not np.array_equal(other.actor_params[0]["w"], s.actor_params[0]["w"])


def test_critic_layer_norm_adds_scale_and_offset_to_hidden_layers_only_and_normalises_them():
    plain = init_agent(jax.random.key(1), O, G, A, CONFIG)
    normed = init_agent(jax.random.key(1), O, G, A, AgentConfig(hidden_size=64, batch_size=32, critic_layer_norm=True))
    assert [sorted(layer) for layer in normed.critic_params] == [["b", "offset", "scale", "w"]] * 3 + [["b", "w"]]
    assert [sorted(layer) for layer in normed.actor_params] == [["b", "w"]] * 4
    assert [sorted(layer) for layer in normed.target_critic_params] == [sorted(layer) for layer in normed.critic_params]
    # The weights are drawn as without it: only the critic's value differs, by the normalisation.
    assert_trees_close(normed.actor_params, plain.actor_params, rtol=0, atol=0)
    np.testing.assert_array_equal(normed.critic_params[0]["w"], plain.critic_params[0]["w"])
    rng = np.random.default_rng(0)
    obs, goal = rng.normal(size=(5, O)).astype(np.float32), rng.normal(size=(5, G)).astype(np.float32)
    action = rng.uniform(-1, 1, size=(5, A)).astype(np.float32)
    x = np.concatenate([obs, goal, action], axis=1)
    expected = x
    for layer in plain.critic_params[:-1]:
        h = expected @ np.asarray(layer["w"]) + np.asarray(layer["b"])
        h = (h - h.mean(axis=1, keepdims=True)) / np.sqrt(h.var(axis=1, keepdims=True) + 1e-5)
        expected = np.maximum(h, 0.0)
    expected = (expected @ np.asarray(plain.critic_params[-1]["w"]))[:, 0]
    np.testing.assert_allclose(critic_apply(normed.critic_params, obs, goal, action), expected, rtol=1e-4, atol=1e-5)
    assert not np.allclose(critic_apply(plain.critic_params, obs, goal, action), expected, atol=1e-3)


def test_critic_layer_norm_state_learns_and_its_scale_moves():
    config = AgentConfig(hidden_size=64, batch_size=32, critic_layer_norm=True)
    s = init_agent(jax.random.key(3), O, G, A, config)
    before, after, new, _ = fit_one_batch(s, make_batch(np.random.default_rng(5), 64), 50)
    assert after < 0.2 * before, (before, after)
    assert not np.allclose(new.critic_params[0]["scale"], 1.0)
    with pytest.raises(ValueError, match=r"agent\.critic_layer_norm: expected true or false, found 1"):
        AgentConfig(critic_layer_norm=1)


TWIN = AgentConfig(hidden_size=64, batch_size=32, twin_critics=True)


def test_twin_critics_are_two_independent_critics_whose_lower_target_the_loss_fits():
    s = init_agent(jax.random.key(1), O, G, A, TWIN)
    plain = init_agent(jax.random.key(1), O, G, A, CONFIG)
    assert [layer["w"].shape for layer in s.critic_params] == [(2, O + G + A, 64), (2, 64, 64), (2, 64, 64), (2, 64, 1)]
    assert_trees_close(s.actor_params, plain.actor_params, rtol=0, atol=0)  # the actor is drawn as without them
    assert not np.allclose(s.critic_params[0]["w"][0], s.critic_params[0]["w"][1])
    first, second = ([{k: v[i] for k, v in layer.items()} for layer in s.critic_params] for i in (0, 1))
    batch = make_batch(np.random.default_rng(2), 16)
    obs_n, goal_n = batch["obs"], batch["goal"]  # fresh normalisers: the identity
    q = critic_apply(s.critic_params, obs_n, goal_n, batch["action"])
    np.testing.assert_allclose(q[0], critic_apply(tuple(first), obs_n, goal_n, batch["action"]), rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(q[1], critic_apply(tuple(second), obs_n, goal_n, batch["action"]), rtol=1e-5, atol=1e-6)
    # The target is r + γ · clip(min of the two target critics); the loss sums both critics' squared errors.
    next_action = actor_apply(s.target_actor_params, batch["next_obs"], goal_n)
    q_next = np.minimum(*critic_apply(s.target_critic_params, batch["next_obs"], goal_n, next_action))
    y = batch["reward"] + 0.98 * np.clip(q_next, -50, 0)
    loss, q_mean = critic_loss(s.critic_params, s, batch)
    np.testing.assert_allclose(loss, np.mean((q[0] - y) ** 2) + np.mean((q[1] - y) ** 2), rtol=1e-5)
    np.testing.assert_allclose(q_mean, np.mean(q), rtol=1e-5)
    # The actor follows the first critic; the curriculum's value is the lower one.
    pi = actor_apply(s.actor_params, obs_n, goal_n)
    expected_actor = -np.mean(critic_apply(tuple(first), obs_n, goal_n, pi)) + np.mean(np.square(pi))
    np.testing.assert_allclose(actor_loss(s.actor_params, s, batch), expected_actor, rtol=1e-5)
    np.testing.assert_allclose(value(s, obs_n, goal_n),
                               np.clip(np.minimum(*critic_apply(s.critic_params, obs_n, goal_n, pi)), -50, 0),
                               rtol=1e-5, atol=1e-6)


def test_twin_critics_learn_and_target_smoothing_changes_the_target_reproducibly():
    s = init_agent(jax.random.key(3), O, G, A, TWIN)
    batch = make_batch(np.random.default_rng(5), 64)
    before, after, new, _ = fit_one_batch(s, batch, 30)
    assert after < 0.3 * before, (before, after)
    smoothing = AgentConfig(target_noise=0.2).target_smoothing
    assert smoothing == (0.2, 0.5) and AgentConfig().target_smoothing is None
    noisy, _ = critic_loss(s.critic_params, s, batch, smoothing)
    assert not np.isclose(float(noisy), before)
    np.testing.assert_array_equal(critic_loss(s.critic_params, s, batch, smoothing)[0], noisy)  # same step: same noise
    # A noise of std 1e-9 changes nothing measurable (a clip of 0 is refused as a setting).
    tiny = critic_loss(s.critic_params, s, batch, (1e-9, 0.5))[0]
    np.testing.assert_allclose(tiny, before, rtol=1e-6)
    smoothed, _ = update_many(s, repeated(batch, 30), target_update_every=1000, target_smoothing=smoothing)
    again, _ = update_many(s, repeated(batch, 30), target_update_every=1000, target_smoothing=smoothing)
    assert_trees_close(smoothed, again, rtol=0, atol=0)
    assert not np.allclose(smoothed.critic_params[0]["w"], new.critic_params[0]["w"])
    with pytest.raises(ValueError, match=r"agent\.target_noise: expected a finite number >= 0, found -0.1"):
        AgentConfig(target_noise=-0.1)


def test_twin_critics_with_layer_norm_normalise_each_critic_on_its_own():
    s = init_agent(jax.random.key(4), O, G, A, AgentConfig(hidden_size=64, twin_critics=True, critic_layer_norm=True))
    assert s.critic_params[0]["scale"].shape == (2, 64) and "scale" not in s.critic_params[-1]
    trained, _ = update_many(s, make_batch(np.random.default_rng(7), 20, 32), target_update_every=5)
    batch = make_batch(np.random.default_rng(8), 9)
    q = critic_apply(trained.critic_params, batch["obs"], batch["goal"], batch["action"])
    for i in (0, 1):
        one = tuple({k: v[i] for k, v in layer.items()} for layer in trained.critic_params)
        np.testing.assert_allclose(q[i], critic_apply(one, batch["obs"], batch["goal"], batch["action"]),
                                   rtol=1e-5, atol=1e-6)


# --------------------------------------------------------------------------------------------------
# Acting and values
# --------------------------------------------------------------------------------------------------


def test_act_is_deterministic_and_bounded(state):
    rng = np.random.default_rng(1)
    obs = (100.0 * rng.normal(size=(64, O))).astype(np.float32)  # far outside the normaliser range
    goal = rng.normal(size=(64, G)).astype(np.float32)
    a1, a2 = np.asarray(act(state, obs, goal)), np.asarray(act(state, obs, goal))
    assert a1.shape == (64, A)
    np.testing.assert_array_equal(a1, a2)
    assert np.all(np.abs(a1) <= 1.0)
    # Inputs are normalised and clipped to ±5 before the actor.
    hp = state.hparams
    obs_n = np.clip((obs - state.obs_normalizer.mean) / state.obs_normalizer.std, -5, 5)
    goal_n = np.clip((goal - state.goal_normalizer.mean) / state.goal_normalizer.std, -5, 5)
    np.testing.assert_allclose(a1, actor_apply(state.actor_params, obs_n, goal_n), rtol=1e-5, atol=1e-6)
    assert float(hp.norm_clip) == 5.0


def with_critic_bias(state: AgentState, bias: float, *, target: bool = False) -> AgentState:
    """Shift the critic's output bias so Q is far above 0 or below -50."""
    field = "target_critic_params" if target else "critic_params"
    params = list(getattr(state, field))
    params[-1] = {"w": params[-1]["w"], "b": params[-1]["b"] + bias}
    return state._replace(**{field: tuple(params)})


def test_value_is_q_of_policy_clipped_to_minus_50_and_0(state):
    rng = np.random.default_rng(2)
    obs = rng.normal(size=(16, O)).astype(np.float32)
    goal = rng.normal(size=(16, G)).astype(np.float32)
    v = np.asarray(value(state, obs, goal))
    assert v.shape == (16,)
    obs_n = normalize(state.obs_normalizer, obs, state.hparams.norm_clip)
    goal_n = normalize(state.goal_normalizer, goal, state.hparams.norm_clip)
    q = critic_apply(state.critic_params, obs_n, goal_n, actor_apply(state.actor_params, obs_n, goal_n))
    np.testing.assert_allclose(v, np.clip(q, -50.0, 0.0), rtol=1e-5, atol=1e-6)
    np.testing.assert_array_equal(value(with_critic_bias(state, 100.0), obs, goal), 0.0)
    np.testing.assert_allclose(value(with_critic_bias(state, -1000.0), obs, goal), -50.0, rtol=1e-6)


# --------------------------------------------------------------------------------------------------
# Losses
# --------------------------------------------------------------------------------------------------


def test_critic_target_clips_the_target_value_then_adds_the_reward_as_the_authors(state):
    batch = make_batch(np.random.default_rng(3), 32)
    reward = batch["reward"]
    assert 0 < np.sum(reward == -1) < len(reward)
    obs_n = normalize(state.obs_normalizer, batch["obs"], 5.0)
    goal_n = normalize(state.goal_normalizer, batch["goal"], 5.0)
    q = np.asarray(critic_apply(state.critic_params, obs_n, goal_n, batch["action"]))
    # Target critic far above 0: clip(Q') = 0, so y = r; the -1 rewards are kept (clipping the sum would drop them).
    loss, q_mean = critic_loss(state.critic_params, with_critic_bias(state, 100.0, target=True), batch)
    np.testing.assert_allclose(loss, np.mean((q - reward) ** 2), rtol=1e-5)
    np.testing.assert_allclose(q_mean, np.mean(q), rtol=1e-5)
    # Target critic far below -50: y = r + 0.98 * (-50), below -50 where r = -1, no terminal mask.
    loss, _ = critic_loss(state.critic_params, with_critic_bias(state, -1000.0, target=True), batch)
    np.testing.assert_allclose(loss, np.mean((q - (reward - 49.0)) ** 2), rtol=1e-5)
    # In range: y = r + gamma * Q_targ(o', g, pi_targ(o', g)).
    next_n = normalize(state.obs_normalizer, batch["next_obs"], 5.0)
    q_next = np.asarray(critic_apply(
        state.target_critic_params, next_n, goal_n, actor_apply(state.target_actor_params, next_n, goal_n)))
    loss, _ = critic_loss(state.critic_params, state, batch)
    np.testing.assert_allclose(loss, np.mean((q - (reward + 0.98 * np.clip(q_next, -50.0, 0.0))) ** 2), rtol=1e-5)


def test_critic_target_sum_option_clips_reward_plus_value(state):
    option = init_agent(jax.random.key(0), O, G, A, AgentConfig(hidden_size=64, target_clip=TargetClip.SUM))
    assert float(option.hparams.clip_sum) == 1.0 and float(state.hparams.clip_sum) == 0.0
    summed = state._replace(hparams=state.hparams._replace(clip_sum=option.hparams.clip_sum))
    batch = make_batch(np.random.default_rng(3), 32)
    obs_n = normalize(state.obs_normalizer, batch["obs"], 5.0)
    goal_n = normalize(state.goal_normalizer, batch["goal"], 5.0)
    q = np.asarray(critic_apply(state.critic_params, obs_n, goal_n, batch["action"]))
    # Far above 0: y = clip(r + 0.98 * big) = 0 for every transition, rewards included.
    loss, _ = critic_loss(state.critic_params, with_critic_bias(summed, 100.0, target=True), batch)
    np.testing.assert_allclose(loss, np.mean(q**2), rtol=1e-5)
    # Far below -50: y = -50.
    loss, _ = critic_loss(state.critic_params, with_critic_bias(summed, -1000.0, target=True), batch)
    np.testing.assert_allclose(loss, np.mean((q + 50.0) ** 2), rtol=1e-5)


def test_lambda_return_target_is_the_weighted_mean_of_the_n_step_returns(state):
    rng = np.random.default_rng(4)
    B, N = 32, 3  # noqa: N806
    batch = make_batch(rng, B)
    batch["reward"] = -(rng.random((B, N)) < 0.5).astype(np.float32)
    batch["next_obs"] = rng.normal(size=(B, N, O)).astype(np.float32)
    weights = rng.random((B, N)).astype(np.float32)
    weights[:4, 2] = 0.0  # transitions whose episode ends after two steps
    batch["return_weights"] = weights / weights.sum(axis=1, keepdims=True)
    obs_n = normalize(state.obs_normalizer, batch["obs"], 5.0)
    goal_n = normalize(state.goal_normalizer, batch["goal"], 5.0)
    q = np.asarray(critic_apply(state.critic_params, obs_n, goal_n, batch["action"]))
    expected_y = np.zeros(B)
    for n in range(1, N + 1):
        next_n = normalize(state.obs_normalizer, batch["next_obs"][:, n - 1], 5.0)
        q_next = np.asarray(critic_apply(state.target_critic_params, next_n, goal_n,
                                         actor_apply(state.target_actor_params, next_n, goal_n)))
        rewards = sum(0.98**i * batch["reward"][:, i] for i in range(n))
        expected_y += batch["return_weights"][:, n - 1] * (rewards + 0.98**n * np.clip(q_next, -50.0, 0.0))
    loss, _ = critic_loss(state.critic_params, state, batch)
    np.testing.assert_allclose(loss, np.mean((q - expected_y) ** 2), rtol=1e-4)
    # All the weight on the first step is the one-step target of the authors.
    one_step = {**batch, "return_weights": np.tile(np.float32([1, 0, 0]), (B, 1))}
    plain = {**batch, "reward": batch["reward"][:, 0], "next_obs": batch["next_obs"][:, 0]}
    plain.pop("return_weights")
    np.testing.assert_allclose(critic_loss(state.critic_params, state, one_step)[0],
                               critic_loss(state.critic_params, state, plain)[0], rtol=1e-6)
    stacked = {k: np.stack([v, v]) for k, v in batch.items()}  # [U, B, ...] through update_many's checks
    assert np.isfinite(update_many(state, stacked, target_update_every=1)[1]["critic_loss"])
    with pytest.raises(ValueError, match=r"batch\['reward'\] of shape \['U', 'B'\] \+ \[N\]"):
        update_many(state, {**stacked, "reward": stacked["reward"][..., 0]}, target_update_every=1)


def test_actor_loss_includes_action_l2_on_tanh_output(state):
    batch = make_batch(np.random.default_rng(4), 32)
    obs_n = normalize(state.obs_normalizer, batch["obs"], 5.0)
    goal_n = normalize(state.goal_normalizer, batch["goal"], 5.0)
    pi = np.asarray(actor_apply(state.actor_params, obs_n, goal_n))
    q_pi = np.asarray(critic_apply(state.critic_params, obs_n, goal_n, pi))
    no_l2 = state._replace(hparams=state.hparams._replace(action_l2=jnp.float32(0.0)))
    np.testing.assert_allclose(actor_loss(state.actor_params, no_l2, batch), -q_pi.mean(), rtol=1e-5)
    np.testing.assert_allclose(
        actor_loss(state.actor_params, state, batch), -q_pi.mean() + np.mean(pi**2), rtol=1e-5
    )


# --------------------------------------------------------------------------------------------------
# Updates
# --------------------------------------------------------------------------------------------------


def test_updates_lower_the_critic_loss_on_a_fixed_batch(state):
    before, after, new, metrics = fit_one_batch(state, make_batch(np.random.default_rng(5), 64), 50)
    assert after < 0.2 * before, (before, after)
    assert set(metrics) == {"critic_loss", "actor_loss", "q_mean"}
    assert all(np.shape(v) == () for v in metrics.values())
    assert_trees_close(new.target_critic_params, state.target_critic_params, rtol=0, atol=0)
    # The actor moved too, and its loss went down against the critic it was trained on.
    assert not np.allclose(new.actor_params[0]["w"], state.actor_params[0]["w"])


def test_update_many_equals_loop_of_update_step_and_target_updates(state):
    U, k = 7, 3  # targets move after updates 3 and 6, not after 7
    batches = make_batch(np.random.default_rng(6), U, 32)
    fused, metrics = update_many(state, batches, target_update_every=k)

    looped, history = state, []
    for i in range(1, U + 1):
        looped, m = update_step(looped, {key: v[i - 1] for key, v in batches.items()})
        history.append(m)
        if i % k == 0:
            looped = update_targets(looped)
    assert_trees_close(fused, looped, rtol=1e-4, atol=1e-6)
    for name in ("critic_loss", "actor_loss", "q_mean"):
        np.testing.assert_allclose(metrics[name], np.mean([m[name] for m in history]), rtol=1e-4, atol=1e-6)

    # The targets really did move, and by the right schedule (k = 2 would give a different state).
    assert not np.allclose(fused.target_critic_params[0]["w"], state.target_critic_params[0]["w"])
    assert not np.allclose(fused.target_critic_params[0]["w"], fused.critic_params[0]["w"])
    other, _ = update_many(state, batches, target_update_every=2)
    assert not np.allclose(other.target_critic_params[0]["w"], fused.target_critic_params[0]["w"], atol=1e-6)


def test_update_targets_is_polyak_095(state):
    moved = state._replace(critic_params=jax.tree_util.tree_map(lambda x: x + 1.0, state.critic_params))
    new = update_targets(moved)
    for t_new, t_old, online in zip(
        leaves(new.target_critic_params), leaves(moved.target_critic_params), leaves(moved.critic_params)
    ):
        np.testing.assert_allclose(t_new, 0.95 * t_old + 0.05 * online, rtol=1e-6, atol=1e-7)
    assert_trees_close(new.target_actor_params, state.actor_params, rtol=1e-6, atol=1e-7)  # online = target


def test_update_batch_validation(state):
    good = make_batch(np.random.default_rng(7), 2, 8)
    with pytest.raises(ValueError, match=r"batch\['goal'\] of shape \(2, 8, 3\).*found \(2, 8, 5\)"):
        update_many(state, {**good, "goal": np.zeros((2, 8, 5), np.float32)}, target_update_every=1)
    with pytest.raises(ValueError, match="keys"):
        update_many(state, {k: v for k, v in good.items() if k != "next_obs"}, target_update_every=1)
    with pytest.raises(ValueError, match="target_update_every"):
        update_many(state, good, target_update_every=0)
    with pytest.raises(ValueError, match=r"reward"):
        update_step(state, good)  # [U, B] batch passed to the single-update function


# --------------------------------------------------------------------------------------------------
# Normaliser
# --------------------------------------------------------------------------------------------------


def test_normalizer_matches_numpy_with_std_floor():
    s = init_agent(jax.random.key(3), O, G, A, CONFIG)
    assert np.all(np.asarray(s.obs_normalizer.std) == 1.0) and np.all(np.asarray(s.obs_normalizer.mean) == 0.0)
    rng = np.random.default_rng(8)
    chunks_obs, chunks_goal = [], []
    for n in (100, 37, 256):
        obs = rng.normal(loc=np.arange(O), scale=np.linspace(0.1, 3.0, O), size=(n, O)).astype(np.float32)
        goal = rng.normal(loc=1.3, scale=0.05, size=(n, G)).astype(np.float32)
        goal[:, 2] = 0.425  # constant: the std floor 0.01 applies
        s = update_normalizers(s, obs, goal)
        chunks_obs.append(obs)
        chunks_goal.append(goal)
    all_obs = np.concatenate(chunks_obs).astype(np.float64)
    all_goal = np.concatenate(chunks_goal).astype(np.float64)
    assert float(s.obs_normalizer.count) == len(all_obs)
    np.testing.assert_allclose(s.obs_normalizer.mean, all_obs.mean(0), rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(s.obs_normalizer.std, np.maximum(all_obs.std(0), 0.01), rtol=1e-4)
    np.testing.assert_allclose(s.goal_normalizer.mean, all_goal.mean(0), rtol=1e-5)
    np.testing.assert_allclose(s.goal_normalizer.std[:2], all_goal.std(0)[:2], rtol=2e-3)
    np.testing.assert_allclose(s.goal_normalizer.std[2], 0.01, rtol=1e-6)
    np.testing.assert_allclose(s.obs_normalizer.total, all_obs.sum(0), rtol=1e-5)
    np.testing.assert_allclose(s.obs_normalizer.total_sq, (all_obs**2).sum(0), rtol=1e-5)
    # Normalised values are clipped to ±5.
    x = np.array([[1.3, 1.3, 0.425 + 1.0]], np.float32)
    np.testing.assert_allclose(normalize(s.goal_normalizer, x, 5.0)[0, 2], 5.0)


# --------------------------------------------------------------------------------------------------
# Config
# --------------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"gamma": 1.0}, "gamma"),
        ({"gamma": 0.0}, "gamma"),
        ({"actor_lr": 0.0}, "actor_lr"),
        ({"critic_lr": -1e-3}, "critic_lr"),
        ({"batch_size": 0}, "batch_size"),
        ({"hidden_layers": 0}, "hidden_layers"),
        ({"hidden_size": 2.5}, "hidden_size"),
        ({"polyak": 1.5}, "polyak"),
        ({"action_l2": -1.0}, "action_l2"),
        ({"norm_std_floor": 0.0}, "norm_std_floor"),
        ({"norm_clip": float("nan")}, "norm_clip"),
    ],
)
def test_config_validation_names_the_field(kwargs, field):
    with pytest.raises(ValueError, match=rf"agent\.{field}: expected .*found .*Fix: e.g. agent\.{field}="):
        AgentConfig(**kwargs)


def test_config_defaults_are_the_authors():
    c = AgentConfig()
    assert (c.hidden_size, c.hidden_layers, c.batch_size) == (256, 3, 256)
    assert (c.actor_lr, c.critic_lr, c.gamma, c.polyak, c.action_l2) == (1e-3, 1e-3, 0.98, 0.95, 1.0)
    assert (c.norm_clip, c.norm_std_floor) == (5.0, 0.01)
    assert c.q_min == pytest.approx(-50.0)
    with pytest.raises(ValueError, match="obs_dim"):
        init_agent(jax.random.key(0), 0, G, A, c)
