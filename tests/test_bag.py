"""Episodes as ROS 2 bags (MCAP): the message definitions against rosbags' ROS 2 Humble store; `lfjax rollout
--mcap` of the committed PQN seed 0 on Hard read back by two independent readers (mcap's ROS 2 reader and
rosbags) and checked against the rollout's own trajectory; the committed recording and its figure's reader."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import jax
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT / "runtime") not in sys.path:
    sys.path.insert(0, str(ROOT / "runtime"))

pytest.importorskip("mcap_ros2")
typesys = pytest.importorskip("rosbags.typesys")

from lfjax_runtime.rosmsg import DEFINITIONS, dependencies, schema_text  # noqa: E402

STORE = typesys.get_typestore(typesys.Stores.ROS2_HUMBLE)
POLICY = ROOT / "results" / "runs" / "pqn" / "seed0"


@pytest.mark.parametrize("type_name", sorted(DEFINITIONS))
def test_definitions_match_ros2_humble(type_name):
    ours = typesys.get_types_from_msg(DEFINITIONS[type_name], type_name)[type_name]
    assert ours == STORE.fielddefs[type_name]  # constants, field names, order and types
    assert set(dependencies(type_name)) <= set(DEFINITIONS)
    assert schema_text(type_name).count("\nMSG: ") == len(dependencies(type_name))


def _yaw_close(a: np.ndarray, b: np.ndarray) -> bool:
    return bool(np.all(np.abs(np.remainder(a - b + math.pi, 2 * math.pi) - math.pi) < 1e-5))


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """`lfjax rollout --mcap` of PQN seed 0 on Hard, and the same episode's trajectory from the rollout itself."""
    from lfjax import load_policy
    from lfjax.env.env import LeaderFollowerEnv
    from lfjax.evaluation.evaluator import episode_distribution
    from lfjax.rollout import main as rollout
    from lfjax.viz.trajectory import make_rollout

    path = tmp_path_factory.mktemp("bag") / "pqn_hard.mcap"
    assert rollout(["--policy", str(POLICY), "--geometry", "hard", "--mcap", str(path)]) == 0
    policy = load_policy(str(POLICY))
    params = episode_distribution("hard").sample(jax.random.PRNGKey(0))
    traj = make_rollout(LeaderFollowerEnv(policy.env_config), policy)(params)
    return path, traj, params, policy.env_config


def test_rollout_bag_read_back_by_mcap_matches_the_trajectory(recorded):
    from lfjax.env.actions import action_table
    from lfjax.recording import read_episode
    from lfjax.viz.draw import world_segments

    path, traj, params, config = recorded
    rec = read_episode(path)
    assert rec["outcome"] == traj.outcome == "success"
    np.testing.assert_allclose(rec["times"], np.arange(traj.steps + 1) * traj.dt, atol=1e-9)
    lead = rec["poses"]["leader"]
    np.testing.assert_array_equal(lead[:, :2], traj.leader[:, :2].astype(np.float64))
    assert _yaw_close(lead[:, 2], traj.leader[:, 2])
    np.testing.assert_array_equal(rec["poses"]["follower"][:, :2], traj.follower[:, :2].astype(np.float64))
    np.testing.assert_array_equal(rec["ranges"], traj.ranges)
    np.testing.assert_allclose(rec["scan_angles"], np.linspace(-config.fov / 2, config.fov / 2, config.num_beams),
                               atol=1e-6)
    np.testing.assert_array_equal(rec["cmd"], np.asarray(action_table(config.action_table), np.float64)[traj.actions])
    np.testing.assert_allclose(rec["walls"], world_segments(params), atol=1e-6)


def test_rollout_bag_read_back_by_rosbags(recorded):
    from mcap.reader import make_reader
    from rosbags.highlevel import AnyReader

    path, traj, _, _ = recorded
    counts: dict[str, int] = {}
    odom, scans, tf = [], [], []
    with AnyReader([path]) as reader:  # rosbags: its own MCAP storage and CDR deserialiser
        for connection, _, raw in reader.messages():
            counts[connection.topic] = counts.get(connection.topic, 0) + 1
            msg = reader.deserialize(raw, connection.msgtype)
            if connection.topic == "/leader/odom":
                odom.append((msg.pose.pose.position.x, msg.pose.pose.position.y, msg.twist.twist.linear.x))
            elif connection.topic == "/leader/scan":
                scans.append(msg.ranges)
            elif connection.topic == "/tf":
                tf.append({t.child_frame_id: (t.transform.translation.x, t.transform.translation.y)
                           for t in msg.transforms})
    n = traj.steps + 1
    assert counts == {"/world/markers": 1, "/tf": n, "/leader/odom": n, "/follower/odom": n, "/leader/scan": n,
                      "/leader/cmd_vel": n - 1, "/leader/action": n - 1, "/episode/outcome": 1}
    odom = np.array(odom)
    np.testing.assert_array_equal(odom[:, :2], traj.leader[:, :2].astype(np.float64))
    step = np.hypot(*np.diff(traj.leader[:, :2].astype(np.float64), axis=0).T) / traj.dt
    # The body-frame twist that moved it: the step's chord projected on the heading (≤ the chord, nearly it).
    assert np.all(np.abs(odom[:-1, 2]) <= step + 1e-6) and np.allclose(np.abs(odom[:-1, 2]), step, rtol=2e-3)
    np.testing.assert_array_equal(np.array(scans), traj.ranges)
    assert [t["follower/base_link"] for t in tf] == [tuple(p) for p in traj.follower[:, :2].astype(np.float64)]
    with open(path, "rb") as f:  # provenance as an MCAP metadata record
        meta = {m.name: m.metadata for m in make_reader(f).iter_metadata()}
    assert meta["lfjax"]["command"].startswith("lfjax rollout --policy") and meta["lfjax"]["git_commit"]


def test_committed_recording_reads_back():
    from lfjax.recording import read_episode

    rec = read_episode(ROOT / "results" / "recordings" / "pqn_seed0_hard.mcap")
    assert rec["outcome"] == "success" and set(rec["poses"]) == {"leader", "follower"}
    assert len(rec["times"]) == len(rec["ranges"]) == len(rec["cmd"]) + 1
