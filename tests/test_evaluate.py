"""The evaluator compiles one rollout per policy architecture, env config and episode count, and reuses it."""

import jax
import jax.numpy as jnp
import numpy as np

import lfjax
from lfjax.env.config import EnvConfig
from lfjax.env.params import as_arrays
from lfjax.evaluation.evaluator import _TRACES, _compiled_rollout, episode_distribution, rollout_episodes
from lfjax.learners.networks import QNetwork
from lfjax.policy import Policy


def _policy(seed: int, hidden: int = 16) -> Policy:
    net = QNetwork(hidden=hidden, num_layers=1, head_hidden=8)
    params = net.init(jax.random.PRNGKey(seed), jnp.zeros((1, 36 * 3)))
    return Policy(params=params, network=net, frame_stack=3, env_config=EnvConfig())


def test_evaluate_compiles_once_per_architecture_and_reuses_it():
    a, b = _policy(0), _policy(1)
    ma = lfjax.evaluate(a, "hard", num_episodes=6, key=jax.random.PRNGKey(0))
    traces = _TRACES[0]
    # other parameters, another key, another geometry distribution: no new program
    mb = lfjax.evaluate(b, "generalization", num_episodes=6, key=jax.random.PRNGKey(1))
    ma2 = lfjax.evaluate(a, "hard", num_episodes=6, key=jax.random.PRNGKey(0))
    assert _TRACES[0] == traces
    assert ma2 == ma  # the cached program gives the same results
    # and it really ran b's parameters: b's rollout equals a fresh, uncached trace of b
    _compiled_rollout.cache_clear()
    mb_fresh = lfjax.evaluate(b, "generalization", num_episodes=6, key=jax.random.PRNGKey(1))
    assert mb_fresh == mb and _TRACES[0] == traces + 1
    # a new architecture or episode count is a new program
    lfjax.evaluate(_policy(0, hidden=24), "hard", num_episodes=6)
    lfjax.evaluate(a, "hard", num_episodes=7)
    assert _TRACES[0] == traces + 3


def test_cached_rollout_acts_with_the_given_parameters():
    """Two policies of one architecture share a program but not their actions."""
    a, b = _policy(0), _policy(1)
    dist = episode_distribution("hard")
    ra = rollout_episodes(a, dist, 8, jax.random.PRNGKey(3), EnvConfig())
    rb = rollout_episodes(b, dist, 8, jax.random.PRNGKey(3), EnvConfig())
    assert not np.array_equal(np.asarray(ra["ret"]), np.asarray(rb["ret"]))


def test_validation_key_is_not_the_evaluation_key():
    """Choosing among policies on the test set's key would make the reported test numbers selected ones."""
    from lfjax.evaluation.evaluator import CLEAN_TEST_KEY, EVAL_KEY, VALIDATION_KEY

    assert VALIDATION_KEY != EVAL_KEY
    assert len({CLEAN_TEST_KEY, EVAL_KEY, VALIDATION_KEY, 1}) == 4  # 1: the earlier second test draw


def test_evaluate_reports_formation_metrics():
    from lfjax.baselines import WaypointController
    from lfjax.env.config import EnvConfig

    # the leader topology: under the predecessor chain three followers are string-unstable (docs/platoons.md)
    m = lfjax.evaluate(WaypointController(), "hard", num_episodes=6,
                       env_config=EnvConfig(num_followers=3, follower_topology="leader"))
    assert m["success_rate"] == 1.0 and m["num_followers"] == 3
    assert len(m["spacing_rmse"]) == len(m["spacing_max"]) == len(m["follower_collision_rate"]) == 3
    assert all(0.0 < r <= x for r, x in zip(m["spacing_rmse"], m["spacing_max"]))
    assert len(m["string_gain"]) == 2 and m["string_gain_max"] == max(m["string_gain"]) > 0
    assert m["follower_collision_rate"] == [0.0, 0.0, 0.0] and m["time_to_last_out_mean"] is None
    one = lfjax.evaluate(WaypointController(), "hard", num_episodes=6)
    assert one["string_gain_max"] is None and len(one["spacing_rmse"]) == 1
    plat = lfjax.evaluate(WaypointController(), "hard", num_episodes=6,
                          env_config=EnvConfig(num_followers=2, success_mode="platoon"))
    assert plat["success_rate"] == 1.0 and plat["time_to_last_out_mean"] > one["time_to_goal_mean"]


def test_formation_metrics_by_hand():
    import numpy as np

    from lfjax.evaluation.evaluator import formation_metrics

    outcome = np.array([4, 1])  # a robot collision, a success
    steps = np.array([10, 30])
    sq = np.array([[4.0, 1.0], [36.0, 9.0]])  # Σ e² per episode, 2 followers
    mx = np.array([[1.0, 0.5], [2.0, 1.0]])
    hit = np.array([[False, True], [True, True]])  # the success's flags must not count
    m = formation_metrics(outcome, steps, sq, mx, hit)
    np.testing.assert_allclose(m["spacing_rmse"], [np.sqrt(40 / 40), np.sqrt(10 / 40)])
    np.testing.assert_allclose(m["spacing_max"], [1.5, 0.75])
    np.testing.assert_allclose(m["string_gain"], [np.sqrt(10 / 40)])
    assert m["string_gain_max"] == m["string_gain"][0]
    assert m["follower_collision_rate"] == [0.0, 0.5]


def test_evaluate_many_equals_one_evaluation_per_policy():
    """Several seeds in one vmapped program give each seed's own `evaluate` result, with faults (the nominal
    program is checked the same way through scripts/score_snapshots.py in tests/test_scripts.py)."""
    from lfjax.evaluation.evaluator import evaluate_many

    pols = [lfjax.load_policy(f"results/runs/pqn/seed{k}") for k in (0, 4)]
    pols.append(Policy(params=jax.tree_util.tree_map(lambda x: x * 0 + 0.01, pols[0].params), network=pols[0].network,
                       frame_stack=3, env_config=pols[0].env_config))  # a constant policy
    for faults in ({"latency": 2},):
        many = evaluate_many(pols, "easy", 24, key=jax.random.PRNGKey(5), faults=faults)
        one = [lfjax.evaluate(p, "easy", 24, key=jax.random.PRNGKey(5), faults=faults) for p in pols]
        for m, o in zip(many, one):  # outcomes and steps exactly; distances to float32 noise (other fusion)
            approx = {"final_distance_mean", "final_distance_std", "return_mean"}
            lists = {"spacing_rmse", "spacing_max", "string_gain"}  # per follower, float32 noise as well
            exact = approx | lists | {"string_gain_max"}
            assert {k: v for k, v in m.items() if k not in exact} == {k: v for k, v in o.items() if k not in exact}
            assert all(abs(m[k] - o[k]) < 1e-5 for k in approx)
            assert all(np.allclose(m[k], o[k], atol=1e-5) for k in lists if m[k])
    assert many[0] != many[1]  # seed 4 fails Easy; seed 0 does not
    with np.testing.assert_raises_regex(ValueError, "one architecture"):
        evaluate_many([pols[0], _policy(0)], "hard", 4)


def test_record_episode_is_the_env_stepped_by_hand():
    """The evaluator's recording rollout (what viz draws) holds the states of reset + step, key for key."""
    import numpy as np

    from lfjax.env import geometry as geo
    from lfjax.env.env import LeaderFollowerEnv
    from lfjax.evaluation.evaluator import record_episode
    from lfjax.viz import StepPolicy, action_sequence_policy

    seq = np.repeat(np.arange(0, 40, 7), 5).astype(np.int32)  # [30]
    params = geo.fixed_geometry(delay_min=1, packet_loss=0.3)  # the channel's draws use the per-step keys
    rec = record_episode(StepPolicy(action_sequence_policy(seq)), params, num_steps=len(seq))
    env = LeaderFollowerEnv()
    key = jax.random.PRNGKey(0)
    geo_key, act_key = jax.random.split(key)
    s = env.reset(jax.random.split(geo_key, 1)[0], as_arrays(params))
    assert np.allclose(rec["states"].leader[0], s.leader)
    k = act_key
    for t in range(len(seq)):
        k, _ = jax.random.split(k)
        s = env.step(jax.random.split(k, 1)[0], s, jnp.int32(seq[t]), as_arrays(params))
        # float32 noise apart (op by op here, compiled and vmapped there): the same states
        for got, want in ((rec["states"].leader[t + 1], s.leader), (rec["states"].follower[t + 1], s.follower),
                          (rec["states"].obs[t + 1], s.obs)):
            assert np.allclose(got, want, atol=1e-4), t
        assert np.array_equal(rec["states"].received_step[t + 1], s.received_step), t
    assert np.array_equal(rec["actions"], seq)
