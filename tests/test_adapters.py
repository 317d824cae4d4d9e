"""The Gymnasium and brax adapters."""

import subprocess
import sys
import warnings

import chex
import gymnasium as gym
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from lfjax.env import OUTCOMES, EnvConfig, GeometryDistribution, eval_params
from lfjax.env.adapters import LeaderFollowerGymEnv
from lfjax.env.adapters.gymnasium_env import ENV_ID, observation_bounds


# ---------------------------------------------------------------- gymnasium
def test_import_lfjax_env_does_not_import_brax():
    code = "import sys, lfjax.env, lfjax.env.adapters; assert 'brax' not in sys.modules, 'brax imported'"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_gymnasium_make_works_after_import_lfjax_alone():
    """`import lfjax` registers the id; the adapter module is imported only when the env is made."""
    code = ("import sys, gymnasium, lfjax; assert 'lfjax.env.adapters.gymnasium_env' not in sys.modules; "
            "env = gymnasium.make('lfjax/LeaderFollower-v0'); obs, _ = env.reset(seed=0); assert obs.shape == (108,)")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_check_env_passes():
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no checker warning either ...
        warnings.filterwarnings("ignore", message=".*alternative render modes.*")  # ... but the no-spec notice
        warnings.filterwarnings("ignore", category=DeprecationWarning)
        check_env(LeaderFollowerGymEnv())


def test_registered_and_check_env_via_make():
    assert ENV_ID in gym.registry
    env = gym.make(ENV_ID, geometry="generalization")
    check_env(env.unwrapped)  # with a spec: also builds the rgb_array variant and renders it
    env.close()


def test_spaces():
    env = LeaderFollowerGymEnv(frame_stack=2)
    assert env.action_space == gym.spaces.Discrete(40)
    assert env.observation_space.shape == (72,) and env.observation_space.dtype == np.float32
    assert np.all(np.isfinite(env.observation_space.low)) and np.all(np.isfinite(env.observation_space.high))


def test_reset_is_deterministic_per_seed():
    env = LeaderFollowerGymEnv(geometry="generalization")
    a, _ = env.reset(seed=3)
    p_a = env.params
    b, _ = env.reset(seed=3)
    c, _ = env.reset(seed=4)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    assert float(p_a.wall_y) != float(env.params.wall_y)  # generalization: a new geometry per seed


def test_rollout_types_and_info():
    env = LeaderFollowerGymEnv(config=EnvConfig(max_steps=20))
    obs, info = env.reset(seed=0)
    assert obs.dtype == np.float32 and obs.shape == (108,)
    assert info["outcome_name"] == "running" and info["step"] == 0
    rng = np.random.default_rng(0)
    for _ in range(20):
        obs, reward, terminated, truncated, info = env.step(int(rng.integers(0, 40)))
        assert type(reward) is float and type(terminated) is bool and type(truncated) is bool
        assert all(isinstance(v, (int, float, str)) for v in info.values())
        assert info["outcome_name"] == OUTCOMES[info["outcome"]]
        np.testing.assert_allclose(sum(info[k] for k in info if k.startswith("r_")), reward, atol=1e-5)
        assert obs in env.observation_space
        if terminated or truncated:
            break
    assert terminated or truncated
    assert info["outcome_name"] != "running"
    if truncated:
        assert info["step"] == 20 and info["outcome_name"] == "timeout"


def test_action_out_of_range_is_clipped():
    env = LeaderFollowerGymEnv()
    env.reset(seed=1)
    a = env.step(1000)
    env.reset(seed=1)
    b = env.step(39)
    np.testing.assert_array_equal(a[0], b[0])


def test_options_params_and_named_geometry():
    env = LeaderFollowerGymEnv(geometry="easy")
    assert float(env.distribution.base.gap_width) == 3.0 and float(env.distribution.strength) == 0.0
    obs, _ = env.reset(seed=0, options={"params": eval_params("hard")})
    assert float(env.params.start_x) == 2.0  # exactly that geometry, no jitter
    np.testing.assert_allclose(obs[:2], [2.3 / 8, -2.0 / 8], atol=1e-6)
    env = LeaderFollowerGymEnv(geometry=GeometryDistribution(eval_params("medium"), 0.3))
    assert float(env.distribution.strength) == pytest.approx(0.3)
    with pytest.raises(ValueError, match="geometry name"):
        LeaderFollowerGymEnv(geometry="nowhere")
    with pytest.raises(ValueError, match="render_mode"):
        LeaderFollowerGymEnv(render_mode="human")
    with pytest.raises(RuntimeError, match="reset"):
        LeaderFollowerGymEnv().step(0)


def test_render_rgb_array():
    env = LeaderFollowerGymEnv(render_mode="rgb_array")
    env.reset(seed=0)
    img = env.render()
    assert img.shape == (160, 160, 3) and img.dtype == np.uint8
    assert (img == 0).any() and (img[..., 0] == 220).any()  # walls and the leader are drawn
    assert LeaderFollowerGymEnv().render() is None


def test_observation_bounds_hold_over_a_rollout():
    # Long random rollouts on a 2-frame env: every observation inside the declared Box.
    env = LeaderFollowerGymEnv(frame_stack=1, geometry="generalization")
    lo, hi = observation_bounds(env.config, 1)
    rng = np.random.default_rng(1)
    for ep in range(3):
        obs, _ = env.reset(seed=ep)
        for _ in range(60):
            obs, _, term, trunc, _ = env.step(int(rng.integers(32, 40)))
            assert np.all(obs >= lo) and np.all(obs <= hi)
            if term or trunc:
                break


# ---------------------------------------------------------------- brax
brax_env = pytest.importorskip("lfjax.env.adapters.brax_env")
training = pytest.importorskip("brax.envs.wrappers.training")


def test_brax_sizes_and_registry():
    import brax.envs

    env = brax_env.BraxLeaderFollower()
    assert env.observation_size == 108 and env.action_size == 40 and env.backend == "jax"
    assert isinstance(brax.envs.get_environment(brax_env.BRAX_ENV_NAME, frame_stack=1), brax_env.BraxLeaderFollower)
    assert brax.envs.get_environment(brax_env.BRAX_ENV_NAME, frame_stack=1).observation_size == 36


def test_brax_action_formats_agree():
    env = brax_env.BraxLeaderFollower()
    idx = env.action_index
    for a in (28, jnp.int32(28), jnp.float32(27.8), jnp.float32(28.3), jnp.asarray([28.0]), jax.nn.one_hot(28, 40)):
        assert int(idx(a)) == 28 and idx(a).dtype == jnp.int32
    with pytest.raises(ValueError, match="action"):
        idx(jnp.zeros((3,)))
    s = jax.jit(env.reset)(jax.random.PRNGKey(0))
    step = jax.jit(env.step)
    by_int = step(s, jnp.int32(28))
    chex.assert_trees_all_equal(by_int, step(s, jax.nn.one_hot(28, 40)))  # scores: argmax
    chex.assert_trees_all_equal(step(s, jnp.int32(1000)), step(s, jnp.int32(39)))  # clipped


def test_brax_own_time_limit():
    env = brax_env.BraxLeaderFollower(config=EnvConfig(max_steps=4), frame_stack=2, geometry="easy")
    s = jax.jit(env.reset)(jax.random.PRNGKey(0))
    assert s.obs.shape == (72,) and float(s.done) == 0.0
    step = jax.jit(env.step)
    for t in range(4):
        s = step(s, jnp.int32(4))  # turn in place
        assert float(s.done) == float(s.info["truncation"]) == (1.0 if t == 3 else 0.0)
    assert int(s.info["outcome"]) == OUTCOMES.index("timeout") and float(s.metrics["timeout"]) == 1.0


def test_brax_training_wrappers_run_jitted():
    b, length = 4, 30
    env = training.wrap(brax_env.BraxLeaderFollower(time_limit=False), episode_length=length)
    keys = jax.random.split(jax.random.PRNGKey(0), b)  # raw uint32 keys, as brax's trainers make them
    assert keys.dtype == jnp.uint32
    state = jax.jit(env.reset)(keys)
    chex.assert_shape(state.obs, (b, 108))

    @jax.jit
    def run(state, key):
        def body(c, _):
            s, k = c
            k, ka = jax.random.split(k)
            s = env.step(s, jax.random.randint(ka, (b,), 32, 40))
            return (s, k), (s.done, s.info["truncation"], s.reward, s.info["steps"])

        return jax.lax.scan(body, (state, key), None, length=2 * length + 5)

    (state, _), (done, trunc, reward, steps) = run(state, jax.random.PRNGKey(1))
    done, trunc, steps = np.asarray(done), np.asarray(trunc), np.asarray(steps)
    assert done.shape == (2 * length + 5, b) and np.all(np.isfinite(np.asarray(reward)))
    assert done.any()
    # Every episode ends by collision (done, no truncation) or by EpisodeWrapper's limit (truncation).
    assert np.all(steps <= length)
    assert np.all(trunc[done == 0] == 0)
    assert np.all(trunc[trunc == 1] == done[trunc == 1])
    assert np.all(steps[trunc == 1] == length)
    chex.assert_shape(state.info["episode_metrics"]["success"], (b,))
    chex.assert_shape(state.pipeline_state.params.wall_y, (b,))


def test_brax_auto_reset_replays_the_first_state():
    env = training.AutoResetWrapper(training.VmapWrapper(brax_env.BraxLeaderFollower(geometry="generalization")))
    keys = jax.random.split(jax.random.PRNGKey(2), 3)
    s0 = jax.jit(env.reset)(keys)
    step = jax.jit(env.step)
    s = s0
    for _ in range(200):
        s = step(s, jnp.full((3,), 36, jnp.int32))  # top speed, gentle left turn: crashes soon
        if bool(s.done.any()):
            break
    assert bool(s.done.any())
    i = int(np.argmax(np.asarray(s.done)))
    np.testing.assert_allclose(np.asarray(s.obs[i]), np.asarray(s0.obs[i]), atol=1e-6)
    np.testing.assert_allclose(float(s.pipeline_state.params.gap_x[i]), float(s0.pipeline_state.params.gap_x[i]))


# ---------------------------------------------------------------- platoons (world.md §17)
def test_gymnasium_passes_platoon_fields_through():
    env = gym.make(ENV_ID, frame_stack=1, num_followers=3, follower_obs="first_and_last",
                   success_mode="platoon", render_mode="rgb_array").unwrapped
    assert env.config.num_followers == 3 and env.config.success_mode == "platoon"
    obs, _ = env.reset(seed=0)
    assert obs.shape == (40,) and env.observation_space.shape == (40,)
    obs, *_ = env.step(0)
    assert env.observation_space.contains(obs)
    assert np.asarray(env._state.inner.follower).shape == (3, 3)
    assert env.render().shape[-1] == 3


def test_brax_passes_platoon_fields_through():
    import brax.envs

    from lfjax.env.adapters import brax_env

    env = brax.envs.get_environment(brax_env.BRAX_ENV_NAME, frame_stack=1, num_followers=2,
                                    follower_topology="leader", follower_obs="first_and_last")
    assert env.config.num_followers == 2 and env.observation_size == 40
    s = jax.jit(env.step)(jax.jit(env.reset)(jax.random.PRNGKey(0)), jnp.int32(3))
    chex.assert_shape(s.pipeline_state.env_state.inner.follower, (2, 3))
    chex.assert_shape(s.obs, (40,))
