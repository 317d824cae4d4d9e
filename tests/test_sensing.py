"""Followers that see (world.md §17): the on-board sensor of the robot ahead against an independent float64
geometric check (it sees through no wall), its fault model; the `dcacc` law's hand-over to ACC when the leader's
link is stale and back when it returns; the unfolding start, which never overlaps two robots, under bursts and
with every message lost; a default-law episode's bits untouched by the new stage."""

from __future__ import annotations

import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from lfjax.baselines.waypoint import WaypointController
from lfjax.env import degrade, sensing
from lfjax.env import geometry as geo
from lfjax.env.config import EnvConfig
from lfjax.env.faults import FaultParams
from lfjax.evaluation.evaluator import episode_distribution, record_episode

FOV, RANGE = 3 * math.pi / 2, 3.0


def _blocked_f64(p: np.ndarray, q: np.ndarray, segments: np.ndarray) -> tuple[bool, bool]:
    """Whether segment p–q properly crosses or touches a wall (float64 orientations), and whether the case is
    within 1e-5 of degenerate (an endpoint on the line, a robot on a wall) and so left out of the comparison."""
    def orient(a, b, c):
        return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])

    hit, near = False, False
    for a, b in segments.reshape(-1, 2, 2):
        o1, o2, o3, o4 = orient(p, q, a), orient(p, q, b), orient(a, b, p), orient(a, b, q)
        scale = max(np.linalg.norm(q - p), 1e-9), max(np.linalg.norm(b - a), 1e-9)
        if min(abs(o1), abs(o2)) / scale[0] < 1e-5 or min(abs(o3), abs(o4)) / scale[1] < 1e-5:
            near = True
        hit |= (o1 * o2 <= 0) and (o3 * o4 <= 0)
    return hit, near


@pytest.mark.parametrize("geometry", ["hard", "generalization"])
def test_the_sensor_sees_through_no_wall(geometry):
    rng = np.random.default_rng(7)
    params = episode_distribution(geometry).sample(jax.random.PRNGKey(3))
    segments = np.asarray(geo.wall_segments(params), np.float64)
    n = 4000
    followers = np.column_stack([rng.uniform(0.1, 7.9, n), rng.uniform(0.1, 7.9, n), rng.uniform(-np.pi, np.pi, n)])
    ahead = followers.copy()
    ahead[:, :2] += rng.normal(0.0, 1.5, (n, 2))  # within and beyond the 3 m range, on both sides of walls
    got = jax.jit(sensing.measure, static_argnums=(3, 4))(jnp.asarray(followers, jnp.float32),
                                                          jnp.asarray(ahead, jnp.float32),
                                                          jnp.asarray(segments, jnp.float32), RANGE, FOV)
    valid = np.asarray(got.valid)
    compared = blocked_seen = visible_seen = 0
    for i in range(n):
        rel = ahead[i, :2] - followers[i, :2]
        r = np.hypot(*rel)
        bearing = math.remainder(math.atan2(rel[1], rel[0]) - followers[i, 2], 2 * math.pi)
        blocked, near = _blocked_f64(followers[i, :2], ahead[i, :2], segments)
        if near or abs(r - RANGE) < 1e-4 or abs(abs(bearing) - FOV / 2) < 1e-4:
            continue
        want = (r <= RANGE) and (abs(bearing) <= FOV / 2) and not blocked
        assert valid[i] == want, (i, followers[i], ahead[i], r, bearing, blocked)
        compared += 1
        blocked_seen += blocked and r <= RANGE and abs(bearing) <= FOV / 2
        visible_seen += want
    assert compared > 3900 and blocked_seen > 100 and visible_seen > 500  # both cases well represented
    r = np.asarray(got.range)[valid]
    np.testing.assert_allclose(r, np.hypot(*(ahead - followers)[valid, :2].T), atol=2e-5)
    where = sensing.position(jnp.asarray(followers, jnp.float32), got)
    np.testing.assert_allclose(np.asarray(where)[valid], ahead[valid, :2], atol=1e-4)


def test_sensor_faults_drop_and_blur_measurements():
    n = 20000
    followers = jnp.zeros((n, 3))
    ahead = jnp.tile(jnp.array([[1.0, 0.0, 0.0]]), (n, 1))
    exact = sensing.measure(followers, ahead, jnp.zeros((0, 4)), RANGE, FOV)
    assert bool(exact.valid.all())
    noisy = sensing.corrupt(jax.random.PRNGKey(0), exact, FaultParams(lidar_noise=0.05, beam_dropout=0.25), RANGE)
    kept = np.asarray(noisy.valid)
    assert abs(kept.mean() - 0.75) < 0.01
    assert abs(np.asarray(noisy.range)[kept].std() - 0.05) < 0.002 and abs(np.asarray(noisy.range)[kept].mean() - 1) < 0.002


def test_dcacc_hands_over_when_stale_and_back_when_messages_return():
    cfg = EnvConfig(num_followers=2, follower_topology="leader", follower_law="dcacc")
    leader = jnp.array([2.0, 3.0, math.pi / 2])
    followers = jnp.array([[2.0, 2.1, math.pi / 2], [2.0, 1.2, math.pi / 2]])
    s = degrade.start(cfg, leader, followers)
    t_cacc = jnp.array([[5.0, 5.0], [6.0, 6.0]])  # far from the ACC targets, so a blend shows
    args = (jnp.zeros((0, 4)), None)

    def run(s, t, stale):
        return degrade.step(cfg, s, jax.random.PRNGKey(t), leader, followers, *args, jnp.int32(t),
                            jnp.array(stale), jnp.array([True, True]), t_cacc, jnp.zeros(2), jnp.zeros((2, 3)),
                            jnp.zeros(2))

    weights = []
    for t in range(1, 8):  # the leader's link goes stale: w rises by the blend rate a step, to 1
        s, targets, _ = run(s, t, [True, False])
        weights.append(float(s.weight[0]))
        assert float(s.weight[1]) == 0.0 and np.allclose(targets[1], t_cacc[1])
    np.testing.assert_allclose(weights, [0.2, 0.4, 0.6, 0.8, 1.0, 1.0, 1.0], atol=1e-6)
    acc = np.asarray(targets[0])  # on the sensor alone: the point d_des − lookahead behind its predecessor
    assert np.linalg.norm(acc - np.array([2.0, 3.0 - (cfg.d_des - cfg.dcacc_lookahead)])) < 1e-5
    s, targets, _ = run(s, 8, [False, False])  # messages return: back by the same rate, a blend on the way
    assert float(s.weight[0]) == pytest.approx(0.8)
    np.testing.assert_allclose(targets[0], 0.2 * t_cacc[0] + 0.8 * acc, atol=1e-5)
    for t in range(9, 14):
        s, targets, _ = run(s, t, [False, False])
    assert float(s.weight[0]) == 0.0 and np.allclose(targets[0], t_cacc[0])


def _episode(cfg: EnvConfig, loss: float, burst: float, seed: int) -> dict:
    params = episode_distribution("hard").sample(jax.random.PRNGKey(seed))
    params = params.replace(packet_loss=np.float32(loss), burst_length=np.float32(burst))
    return record_episode(WaypointController(), params, jax.random.PRNGKey(100 + seed), env_config=cfg, num_steps=200)


@pytest.mark.parametrize("loss,burst", [(0.3, 5.0), (1.0, 0.0)])
def test_the_unfolding_start_never_overlaps_two_robots(loss, burst):
    cfg = EnvConfig(num_followers=8, follower_topology="leader", follower_law="dcacc", success_mode="platoon",
                    bursts=burst > 0)
    for seed in range(3):
        rec = _episode(cfg, loss, burst, seed)
        s, steps = rec["states"], int(rec["steps"])
        robots = np.concatenate([np.asarray(s.leader)[:, None, :2], np.asarray(s.follower)[:, :, :2]], 1)  # [T, 9, 2]
        d = np.linalg.norm(robots[:, :, None] - robots[:, None, :], axis=-1)[: steps + 1]
        d[:, np.arange(9), np.arange(9)] = np.inf
        assert d.min() > 2 * cfg.body_radius, (seed, d.min(), np.unravel_index(d.argmin(), d.shape))
        moved = np.linalg.norm(np.diff(np.asarray(s.follower)[:, :, :2], axis=0), axis=-1)  # [T, N]
        released = np.asarray(s.sensing.released)
        assert not moved[~released[1:]].any()  # a follower not yet released stands still
        if loss == 1.0:  # no messages: each one waits for the gap ahead to open, in order down the chain
            first = [int(np.argmax(released[:, k])) for k in range(8)]
            assert first == sorted(first) and first[0] > 0 and released[-1].all(), first


def test_the_defaults_pd_for_one_follower_dcacc_on_the_leaders_path_for_more():
    one, many = EnvConfig(), EnvConfig(num_followers=3)
    assert (one.law, one.topology) == ("pd", "predecessor") and (many.law, many.topology) == ("dcacc", "leader")
    assert dataclasses.replace(one, num_followers=8).law == "dcacc"  # "auto" is read when it is used
    assert EnvConfig(num_followers=3, follower_law="cacc").law == "cacc"
    params = episode_distribution("hard").sample(jax.random.PRNGKey(0))
    rec = record_episode(WaypointController(), params, jax.random.PRNGKey(1), env_config=one, num_steps=60)
    assert rec["states"].sensing is None  # one follower: the paper's law, no sensing stage compiled
