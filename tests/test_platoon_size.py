"""A per-episode platoon size (world.md §17): with `variable_platoon`, the first `EnvParams.platoon_size` of the
N followers take part and the rest are absent; an 8-slot world with k present is the k-follower world."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from lfjax.config import load_config
from lfjax.env import geometry as geo
from lfjax.env.config import EnvConfig
from lfjax.env.env import LeaderFollowerEnv
from lfjax.env.params import EnvParams, as_arrays


def _rollout(cfg: EnvConfig, params: EnvParams, steps: int = 200):
    env = LeaderFollowerEnv(cfg)
    actions = jnp.asarray(np.random.default_rng(2).integers(0, 40, steps), jnp.int32)
    key = jax.random.PRNGKey(5)
    step = lambda s, a: (env.step(key, s, a, params),) * 2  # noqa: E731
    return jax.jit(lambda p: jax.lax.scan(step, env.reset(key, p), actions)[1])(as_arrays(params))


@pytest.mark.parametrize("law, topology", [("pd", "predecessor"), ("cacc", "leader")])
@pytest.mark.parametrize("size", [1, 3])
def test_k_present_of_eight_is_the_k_follower_world(size, law, topology):
    kw = dict(follower_topology=topology, follower_law=law, success_mode="platoon", follower_obs="first_and_last")
    small = _rollout(EnvConfig(num_followers=size, **kw), geo.fixed_geometry())
    eight = _rollout(EnvConfig(num_followers=8, variable_platoon=True, **kw), geo.fixed_geometry(platoon_size=size))
    full = _rollout(EnvConfig(num_followers=8, variable_platoon=True, **kw), geo.fixed_geometry())
    assert not np.allclose(full.reward, eight.reward, atol=1e-5)  # the absent ones would have counted
    for name in ("leader", "obs", "reward", "terminated"):
        assert np.allclose(getattr(small, name), getattr(eight, name), atol=1e-5), name
    assert np.allclose(small.follower, eight.follower[:, :size], atol=1e-5)
    assert np.array_equal(small.info["outcome"], eight.info["outcome"])
    assert not np.asarray(eight.info["follower_collided"])[:, size:].any()
    assert not np.asarray(eight.info["spacing_error"])[:, size:].any()


def test_platoon_size_zero_is_every_follower_bit_for_bit():
    kw = dict(num_followers=3, follower_topology="leader", success_mode="platoon", follower_obs="first_and_last")
    fixed = _rollout(EnvConfig(**kw), geo.fixed_geometry())
    varying = _rollout(EnvConfig(variable_platoon=True, **kw), geo.fixed_geometry())
    for name in ("leader", "follower", "obs", "reward", "terminated"):
        assert np.array_equal(getattr(fixed, name), getattr(varying, name)), name


def test_the_training_channel_draws_a_platoon_size_per_episode():
    over = {"env": {"num_followers": 8, "variable_platoon": True},
            "channel": {"randomise": True, "platoon_size": [2, 5]}}
    cfg = load_config("pqn_platoon", over)
    dist = cfg.channel.distribution(cfg.env.tau_delay)
    sizes = {int(dist.apply(jax.random.PRNGKey(k), geo.fixed_geometry()).platoon_size) for k in range(64)}
    assert sizes == {2, 3, 4, 5}


@pytest.mark.parametrize("over, says", [
    ({"channel": {"randomise": True, "platoon_size": [1, 3]}},
     r"channel.platoon_size must be \(0, 0\) unless env.variable_platoon"),
    ({"env": {"variable_platoon": True}, "channel": {"platoon_size": [1, 4]}}, r"within \[1, env.num_followers = 3\]"),
    ({"env": {"variable_platoon": True}, "channel": {"platoon_size": [0, 2]}}, r"ChannelDistribution.platoon_size must be"),
])
def test_bad_platoon_sizes_are_refused(over, says):
    with pytest.raises(ValueError, match=says):
        load_config("pqn_platoon", over)
    with pytest.raises(ValueError, match=r"EnvParams.platoon_size must be in \[0, 8\]"):
        geo.fixed_geometry(platoon_size=9)
