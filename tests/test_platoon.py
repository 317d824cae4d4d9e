"""Platoons (world.md §17): N followers, topologies, the channel, start poses, collisions, platoon success,
the observation layout. The N = 1 env is checked bit for bit against golden trajectories of the env before
followers became a chain (tests/data/golden_env_n1.npz, scripts/record_golden_env.py)."""

from __future__ import annotations

import functools
import math
import pathlib

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from lfjax.env import follower as fol
from lfjax.env import geometry as geo
from lfjax.env.chain import start_chain
from lfjax.env.config import EnvConfig
from lfjax.env.env import LeaderFollowerEnv
from lfjax.env.observation import ObsLayout
from lfjax.env.outcome import OUTCOMES
from lfjax.env.params import EnvParams, as_arrays

GOLDEN = pathlib.Path(__file__).parent / "data" / "golden_env_n1.npz"
CODE = {name: i for i, name in enumerate(OUTCOMES)}
KEY = jax.random.PRNGKey(0)


@functools.cache
def _jitted(cfg: EnvConfig):
    env = LeaderFollowerEnv(cfg)
    return env, jax.jit(env.reset), jax.jit(env.step)


def _golden_episode(data, e: int) -> tuple[EnvParams, np.ndarray, dict[str, np.ndarray]]:
    prefix = f"ep{e}/"
    params = EnvParams(**{k[len(prefix) + 7:]: data[k] for k in data if k.startswith(prefix + "params/")})
    leaves = {k[len(prefix):]: data[k] for k in data if k.startswith(prefix) and "/params/" not in k
              and not k.endswith("/actions")}
    return params, data[prefix + "actions"], leaves


# ---------------------------------------------------------------- N = 1 is today's env, bit for bit
def test_n1_matches_golden():
    data = np.load(GOLDEN)
    episodes = sorted({int(k.split("/")[0][2:]) for k in data})
    _, reset, step = _jitted(EnvConfig(num_followers=1))
    for e in episodes:
        params, actions, golden = _golden_episode(data, e)
        s = reset(KEY, params)
        states = [s]
        for t, a in enumerate(actions):
            s = step(jax.random.fold_in(KEY, 1000 + t), s, jnp.int32(a), params)  # any key: the channel is fixed
            states.append(s)
        flat = [dict((("/".join(str(getattr(p, "name", getattr(p, "key", p))) for p in path)), np.asarray(x))
                     for path, x in jax.tree_util.tree_flatten_with_path(st)[0]) for st in jax.device_get(states)]
        for name, want in golden.items():
            got = np.stack([f[name] for f in flat])
            got = got.reshape(want.shape)  # follower [T, 1, 3] → [T, 3], delay_buffer [T, 1, L, 3] → [T, L, 3]
            assert got.dtype == want.dtype, name
            assert np.array_equal(got, want), f"episode {e}: {name} differs (max |Δ| "\
                f"{np.max(np.abs(got.astype(np.float64) - want.astype(np.float64)))})"


# ---------------------------------------------------------------- config
@pytest.mark.parametrize("kwargs, field", [
    (dict(num_followers=0), "num_followers"), (dict(num_followers=9), "num_followers"),
    (dict(num_followers=2.0), "num_followers"), (dict(num_followers=True), "num_followers"),
    (dict(follower_topology="ring"), "follower_topology"), (dict(success_mode="all"), "success_mode"),
    (dict(follower_obs="last"), "follower_obs"),
])
def test_config_rejects(kwargs, field):
    with pytest.raises(ValueError, match=f"EnvConfig.{field} must be"):
        EnvConfig(**kwargs)


def test_params_reject_delays_beyond_the_buffer():
    with pytest.raises(ValueError, match="EnvParams.delay_max must be in"):
        geo.validate_params(EnvParams(delay_min=2, delay_max=5), tau_delay=4)
    with pytest.raises(ValueError, match="EnvParams.delay_max must be in"):
        geo.validate_params(EnvParams(delay_min=3, delay_max=2))
    with pytest.raises(ValueError, match="EnvParams.packet_loss must be in"):
        geo.validate_params(EnvParams(packet_loss=1.5))
    geo.validate_params(EnvParams(delay_min=0, delay_max=4, packet_loss=1.0))


# ---------------------------------------------------------------- start poses
def _drawable_geometries(key: jax.Array, count: int) -> EnvParams:
    """Geometries the curriculum or the evaluation can draw: widths from phase 1 to Hard, strength 0..1."""
    k1, k2, k3 = jax.random.split(key, 3)
    lam = jax.random.uniform(k1, (count,))
    strength = jnp.where(jnp.arange(count) % 4 == 0, 1.0, jax.random.uniform(k2, (count,)))  # the edge often
    draw = lambda k, lam, s: geo.sample_geometry(k, EnvParams(gap_width=3.0 - lam, door_width=2.0 - lam), s)  # noqa: E731
    return jax.vmap(draw)(jax.random.split(k3, count), lam, strength)


@pytest.mark.parametrize("topology", ["predecessor", "leader"])
@pytest.mark.parametrize("n", [1, 2, 4, 8])  # every other N's positions are the front of N = 8's (next test)
def test_start_chain_is_valid_in_every_drawable_geometry(n, topology):
    cfg = EnvConfig(num_followers=n, follower_topology=topology)
    env = LeaderFollowerEnv(cfg)
    params = _drawable_geometries(jax.random.PRNGKey(n), 4000)
    s = jax.jit(jax.vmap(env.reset))(jax.random.split(KEY, 4000), params)
    clear = np.asarray(s.info["follower_clearances"])  # [B, N]
    assert clear.min() >= cfg.body_radius, f"a follower starts {clear.min():.3f} m from a wall"
    robots = np.concatenate([np.asarray(s.leader)[:, None, :2], np.asarray(s.follower)[:, :, :2]], 1)
    d = np.linalg.norm(robots[:, :, None] - robots[:, None], axis=-1) + 1e9 * np.eye(n + 1)
    assert d.min() >= 2 * cfg.body_radius, f"two robots start {d.min():.3f} m apart"
    # Neighbours d_des apart, and every follower starts on its own target (no start transient).
    np.testing.assert_allclose(np.linalg.norm(robots[:, 1:] - robots[:, :-1], axis=-1), cfg.d_des, atol=1e-5)
    np.testing.assert_allclose(np.asarray(s.follower_errors)[..., :2], 0.0, atol=1e-5)
    outcome = np.asarray(s.info["outcome"])
    assert np.all(outcome == 0)


def test_a_shorter_start_chain_is_the_front_of_the_longest():
    k1, k2, k3 = jax.random.split(KEY, 3)
    leaders = jnp.stack([jax.random.uniform(k1, (256,), minval=0.5, maxval=7.5),
                         jax.random.uniform(k2, (256,), minval=0.5, maxval=2.5),
                         jax.random.uniform(k3, (256,), minval=-math.pi, maxval=math.pi)], -1)  # [256, 3]
    longest = np.asarray(jax.vmap(lambda p: start_chain(EnvConfig(num_followers=8), p))(leaders))  # [256, 8, 3]
    for n in range(1, 8):
        chain = np.asarray(jax.vmap(lambda p, n=n: start_chain(EnvConfig(num_followers=n), p))(leaders))
        np.testing.assert_allclose(chain[:, :, :2], longest[:, :n, :2], atol=1e-6)


def test_start_chain_follower_1_is_straight_behind():
    leader = jnp.asarray([2.0, 1.7, math.pi / 2])
    for n in (1, 4):
        chain = np.asarray(start_chain(EnvConfig(num_followers=n), leader))
        np.testing.assert_allclose(chain[0, :2], [2.0, 0.8], atol=1e-6)
    np.testing.assert_allclose(np.asarray(start_chain(EnvConfig(), leader))[0, 2], math.pi / 2)


# ---------------------------------------------------------------- the channel
def _run(cfg: EnvConfig, params: EnvParams, steps: int, seed: int = 0):
    """`steps` steps of random actions (episode ends ignored) → the stacked states [T, ...]."""
    env, reset, step = _jitted(cfg)
    acts = jax.random.randint(jax.random.PRNGKey(seed), (steps,), 0, 40)

    @jax.jit
    def run(params):
        s0 = env.reset(KEY, params)

        def body(s, x):
            k, a = x
            s = env.step(k, s, a, params)
            return s, (s, env.follower_targets(s))

        return s0, jax.lax.scan(body, s0, (jax.random.split(jax.random.PRNGKey(seed + 1), steps), acts))[1]

    return run(as_arrays(params))


@pytest.mark.parametrize("topology", ["predecessor", "leader"])
def test_total_packet_loss_freezes_every_target(topology):
    cfg = EnvConfig(num_followers=3, follower_topology=topology, follower_law="pd")  # the paper's law: blind
    s0, (traj, targets) = _run(cfg, EnvParams(delay_min=0, delay_max=4, packet_loss=1.0), 80)
    env = LeaderFollowerEnv(cfg)
    t0 = np.asarray(env.follower_targets(s0))
    assert np.abs(np.asarray(traj.leader)[-1, :2] - np.asarray(s0.leader)[:2]).max() > 0.1  # the leader moved
    np.testing.assert_array_equal(np.asarray(targets), np.broadcast_to(t0, targets.shape))
    np.testing.assert_array_equal(np.asarray(traj.received_step), 0)


@pytest.mark.parametrize("topology", ["predecessor", "leader"])
def test_jitter_keeps_the_message_age_within_the_delay_range(topology):
    d_min, d_max = 1, 4
    cfg = EnvConfig(num_followers=3, follower_topology=topology)
    _, (traj, _) = _run(cfg, EnvParams(delay_min=d_min, delay_max=d_max), 120)
    t = np.asarray(traj.step_count)[:, None]
    age = (t - np.asarray(traj.received_step))[d_max:]  # [T − d_max, N], once a message must have arrived
    assert age.min() >= d_min and age.max() <= d_max
    assert len(np.unique(age)) >= 3  # the delay does vary


def test_a_lossy_channel_holds_the_last_message():
    cfg = EnvConfig(num_followers=2)
    _, (traj, _) = _run(cfg, EnvParams(delay_min=4, delay_max=4, packet_loss=0.5), 200)
    age = np.asarray(traj.step_count)[:, None] - np.asarray(traj.received_step)
    assert age[4:].min() >= 4 and age.max() > 4  # lost messages age the held one


def test_channel_distribution_off_samples_exactly_the_geometry():
    base = as_arrays(EnvParams(gap_width=2.5, door_width=1.5))
    keys = jax.random.split(KEY, 64)
    off = jax.vmap(geo.GeometryDistribution(base, 0.7).sample)(keys)
    plain = jax.vmap(geo.sample_geometry, in_axes=(0, None, None))(keys, base, 0.7)
    jax.tree_util.tree_map(lambda a, b: np.testing.assert_array_equal(np.asarray(a), np.asarray(b)), off, plain)
    channel = geo.ChannelDistribution.make(delay_min=(0, 2), delay_max=(2, 4), packet_loss=(0.0, 0.3))
    on = jax.vmap(geo.GeometryDistribution(base, 0.7, channel).sample)(keys)
    for f in ("wall_y", "gap_x", "door_y", "start_x", "start_y", "start_theta"):
        np.testing.assert_array_equal(np.asarray(getattr(on, f)), np.asarray(getattr(plain, f)))
    d_min, d_max, loss = (np.asarray(getattr(on, f)) for f in ("delay_min", "delay_max", "packet_loss"))
    assert d_min.dtype == np.int32 and set(d_min.tolist()) == {0, 1, 2}
    assert np.all(d_max >= d_min) and d_max.max() == 4 and np.all(d_max >= 2)
    assert 0.0 <= loss.min() and loss.max() <= 0.3 and loss.std() > 0.05
    geo.validate_params(jax.device_get(on))


# ---------------------------------------------------------------- collisions
def _step_from(cfg: EnvConfig, edit, params=None):
    """Reset on Hard, edit the state, take one standing-still step (action 0: v = 0)."""
    env, reset, step = _jitted(cfg)
    params = geo.eval_params("hard") if params is None else params
    s = edit(reset(KEY, params))
    return step(KEY, s, jnp.int32(0), params)


def test_a_follower_at_a_wall_is_named():
    def edit(s):  # follower 2 (index 1) onto the bottom wall
        return s.replace(follower=s.follower.at[1, 1].set(0.1))

    s = _step_from(EnvConfig(num_followers=3), edit)
    assert int(s.info["outcome"]) == CODE["collision_follower"]
    assert int(s.info["collided_follower"]) == 1
    np.testing.assert_array_equal(np.asarray(s.info["follower_collided"]), [False, True, False])


def test_two_followers_touching_is_a_robot_collision():
    def edit(s):  # follower 3 right next to follower 2
        return s.replace(follower=s.follower.at[2, :2].set(s.follower[1, :2] + jnp.asarray([0.0, 0.3])))

    s = _step_from(EnvConfig(num_followers=3), edit)
    assert int(s.info["outcome"]) == CODE["collision_robots"]
    assert int(s.info["collided_follower"]) == 1  # the lower index of the pair
    np.testing.assert_array_equal(np.asarray(s.info["follower_collided"]), [False, True, True])


def test_no_collision_names_no_follower():
    s = _step_from(EnvConfig(num_followers=3), lambda s: s)
    assert int(s.info["outcome"]) == CODE["running"] and int(s.info["collided_follower"]) == -1


# ---------------------------------------------------------------- platoon success
def _waypoint_episode(cfg: EnvConfig, params: EnvParams):
    from lfjax.baselines import WaypointController
    from lfjax.viz import make_rollout

    return make_rollout(LeaderFollowerEnv(cfg), WaypointController())(params)


def test_platoon_mode_runs_until_every_robot_is_out():
    params = geo.eval_params("hard")
    lead = _waypoint_episode(EnvConfig(num_followers=2), params)
    plat = _waypoint_episode(EnvConfig(num_followers=2, success_mode="platoon"), params)
    assert lead.outcome == "success" and plat.outcome == "success"
    assert plat.steps > lead.steps  # the chain still had to come out
    robots_x = np.concatenate([plat.leader[:, None, 0], plat.followers[:, :, 0]], 1)  # [T+1, N+1]
    assert np.all(robots_x[-1] > geo.WORLD_SIZE) and not np.all(robots_x[-2] > geo.WORLD_SIZE)
    assert np.all(lead.followers[-1, :, 0] < geo.WORLD_SIZE)  # leader mode ends with the chain inside
    # The leader drives on after the goal (it is not held there, or the chain would stop short of the door).
    assert plat.leader[-1, 0] > lead.leader[-1, 0] + 0.3


# ---------------------------------------------------------------- observation layout
def test_obs_layout_default_and_extended():
    assert EnvConfig().obs_dim == 36 and EnvConfig(num_followers=5).obs_dim == 36
    lay = EnvConfig(follower_obs="first_and_last").obs_layout
    assert lay.dim == 40 and lay.lidar == slice(19, 40) and lay.last_follower == slice(15, 19)
    assert ObsLayout().lidar == slice(15, 36) and ObsLayout().last_follower == slice(15, 15)
    lo, hi = lay.bounds(EnvConfig())
    assert lo.shape == hi.shape == (40,) and np.all(lo < hi)


@pytest.mark.parametrize("n", [1, 4])
def test_extended_observation_describes_the_last_follower(n):
    cfg = EnvConfig(num_followers=n, follower_obs="first_and_last")
    base = EnvConfig(num_followers=n)
    _, (traj, _) = _run(cfg, geo.eval_params("hard"), 40)
    _, (traj0, _) = _run(base, geo.eval_params("hard"), 40)
    lay, obs = cfg.obs_layout, np.asarray(traj.obs)
    np.testing.assert_array_equal(obs[:, :15], np.asarray(traj0.obs)[:, :15])  # the default head unchanged
    np.testing.assert_array_equal(obs[:, lay.lidar], np.asarray(traj0.obs)[:, 15:])
    leader, last = np.asarray(traj.leader), np.asarray(traj.follower)[:, -1]
    rel = last[:, :2] - leader[:, :2]
    d = np.linalg.norm(rel, axis=-1)
    np.testing.assert_allclose(obs[:, lay.index("d_last")], d / cfg.obs_dlf_scale, rtol=1e-5)
    bearing = np.arctan2(rel[:, 1], rel[:, 0]) - leader[:, 2]
    np.testing.assert_allclose(obs[:, lay.index("sin_beta_last")], np.sin(bearing), atol=1e-5)
    np.testing.assert_allclose(obs[:, lay.index("cos_beta_last")], np.cos(bearing), atol=1e-5)
    clear = np.asarray(traj.info["follower_clearances"])[:, -1]
    np.testing.assert_allclose(obs[:, lay.index("last_follower_clearance")], np.minimum(clear / 3.0, 1.0), rtol=1e-6)


def test_channel_step_delivers_the_newest_arrived_message():
    """By hand: message s carries pose s; late and simultaneous arrivals (L = 5)."""
    # send step → delay. Arrivals: 1 → 5 (late, older than the one held then: ignored), 2 → 3, 6 and 7 → 8
    # together (the newer wins), 8 → 8 (no delay), 3, 4, 5 → 7, 8, 9 (older than 8's by then).
    delays = {1: 4, 2: 1, 3: 4, 4: 4, 5: 4, 6: 2, 7: 1, 8: 0, 9: 4}
    want = {1: 0, 2: 0, 3: 2, 4: 2, 5: 2, 6: 2, 7: 3, 8: 8, 9: 8}  # step → send step of the message held
    buf, head = fol.init_delay_buffer(jnp.zeros(3), 4)
    buf, arrival = buf[None], jnp.zeros((1, 5), jnp.int32)
    received, received_step = jnp.zeros((1, 3)), jnp.zeros((1,), jnp.int32)
    for t in range(1, 10):
        d = jnp.asarray([delays.get(t, 4)], jnp.int32)
        buf, head, arrival, received, received_step = fol.channel_step(
            buf, head, arrival, received, received_step, jnp.full((1, 3), float(t)), jnp.int32(t), d,
            jnp.zeros((1,), bool))
        assert int(received_step[0]) == want[t], t
        assert float(received[0, 0]) == want[t], t  # the pose that came with it


def test_a_follower_touching_the_leader_is_named():
    def edit(s):  # follower 1 right behind the leader
        return s.replace(follower=s.follower.at[0, :2].set(s.leader[:2] - jnp.asarray([0.0, 0.3])))

    s = _step_from(EnvConfig(num_followers=3), edit)
    assert int(s.info["outcome"]) == CODE["collision_robots"] and int(s.info["collided_follower"]) == 0
    np.testing.assert_array_equal(np.asarray(s.info["follower_collided"]), [True, False, False])
