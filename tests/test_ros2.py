"""The ROS 2 package runtime/ros2 (lfjax_ros2) without ROS: stand-in rclpy, message, service, tf2_ros and
launch modules are put in sys.modules, the nodes are built on them and driven tick by tick with a stand-in
clock, and what they publish is read back.

Covered: sensor-data QoS for scans; TwistStamped by default, Twist with use_stamped false; no motion until
enabled, zero when disabled; the latched e-stop; `tick_on: scan`; the reset service; the arrival latch;
staleness from header stamps and the frame stack cleared after a pause; future stamps refused; scan frame_id
checked; the pose from TF with the odom topic as the fallback; follower poses in other frames; the safety shield
applied; the follower's PD law (a hand case, lfjax parity, a closed loop); the launch file declares both nodes;
the package files; the stand-ins (`lfjax_ros2.standin`) install and uninstall; the faults the nodes' fuzz
(tests/support/fuzz_nodes.py, run by scripts/fuzz_nodes.py) found (poses that are not finite or not unit
quaternions, a scan that does not fit its header, non-finite commands or observations, NaN scan angles without
the shield); the fuzz's checks as a hypothesis property, and its record.
"""

from __future__ import annotations

import ast
import dataclasses
import importlib
import importlib.util
import json
import math
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "runtime" / "ros2"
for path in (ROOT / "runtime", PKG):
    if str(path) not in sys.path:
        sys.path.insert(0, str(path))

from lfjax_ros2 import core, standin  # noqa: E402
from lfjax_ros2.follower_law import FollowerLaw, pd_command, point_errors, virtual_target  # noqa: E402
from lfjax_ros2.standin import (  # noqa: E402
    QOS_SENSOR_DATA,
    Bool,
    Buffer,
    Header,
    LaserScan,
    Node,
    Odometry,
    Parameter,
    Pose,
    PoseStamped,
    PoseWithCovariance,
    Quaternion,
    ReliabilityPolicy,
    Time,
    Transform,
    TransformStamped,
    Trigger,
    Twist,
    TwistStamped,
    TwistWithCovariance,
    Vector3,
    _module,
)

# ----------------------------------------------------------------------------------------------------------
# Stand-in ROS (lfjax_ros2.standin): messages as dataclasses with the ROS fields, a Node that records what it
# was asked for.


@pytest.fixture
def ros(monkeypatch):
    """Stand-in ROS modules in sys.modules → `lfjax_ros2.ros.load()` of them."""
    for name, mod in standin.modules().items():
        monkeypatch.setitem(sys.modules, name, mod)
    standin.reset_clock()
    from lfjax_ros2 import ros as adapter

    return adapter.load()


# ----------------------------------------------------------------------------------------------------------
# Messages and driving helpers

FOV = math.radians(270)
RAYS = 541


def _stamp(t: float) -> Time:
    sec = math.floor(t)
    return Time(int(sec), int(round((t - sec) * 1e9)))


def _quat(yaw: float) -> Quaternion:
    return Quaternion(0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))


def scan_msg(t: float, frame: str = "laser", ranges: Any = None) -> LaserScan:
    """A 270°, 541-ray scan, 10 m range; +inf (no return) unless `ranges` is given."""
    r = [math.inf] * RAYS if ranges is None else list(ranges)
    return LaserScan(Header(_stamp(t), frame), -FOV / 2, FOV / 2, FOV / (RAYS - 1), 0.05, 10.0, r)


def wall_ahead(distance: float) -> list[float]:
    """Ranges of a wall `distance` m ahead, across the scan's front."""
    a = -FOV / 2 + FOV / (RAYS - 1) * np.arange(RAYS)
    return [distance / math.cos(x) if abs(x) < math.radians(60) else math.inf for x in a]


def odom_msg(t: float, pose: tuple, frame: str = "odom", twist: tuple = (0.0, 0.0)) -> Odometry:
    p = Pose(Vector3(pose[0], pose[1], 0.0), _quat(pose[2]))
    tw = TwistWithCovariance(Twist(Vector3(twist[0], 0.0, 0.0), Vector3(0.0, 0.0, twist[1])))
    return Odometry(Header(_stamp(t), frame), "base_link", PoseWithCovariance(p), tw)


def pose_msg(t: float, pose: tuple, frame: str) -> PoseStamped:
    return PoseStamped(Header(_stamp(t), frame), Pose(Vector3(pose[0], pose[1], 0.0), _quat(pose[2])))


def transform(t: float, pose: tuple, parent: str = "odom", child: str = "base_link") -> TransformStamped:
    return TransformStamped(Header(_stamp(t), parent), child,
                            Transform(Vector3(pose[0], pose[1], 0.0), _quat(pose[2])))


START = (2.0, 1.7, math.pi / 2)  # the leader's start in lfjax's Hard world (mission frame = odom frame here)
BEHIND = (-0.9, 0.0, 0.0)  # the follower 0.9 m behind, in the leader's base frame


def make_node(ros: Any, which: str, **params: Any) -> Any:
    module = importlib.import_module(f"lfjax_ros2.{which}")
    overrides = [Parameter(k.replace("__", "."), value=v) for k, v in params.items()]
    return module.node_class(ros)(parameter_overrides=overrides)


def leader(ros: Any, exported: Path, **params: Any) -> Any:
    return make_node(ros, "leader", policy_dir=str(exported), use_tf=params.pop("use_tf", False), **params)


def feed_leader(node: Any, pose: tuple = START, follower: tuple = BEHIND, scan: LaserScan | None = None,
                t: float | None = None) -> None:
    """One fresh message of each leader input, stamped now (or at `t`)."""
    now = Node.clock.t if t is None else t
    node.subscriptions["scan"].callback(scan if scan is not None else scan_msg(now))
    node.subscriptions["odom"].callback(odom_msg(now, pose))
    node.subscriptions["follower_pose"].callback(pose_msg(now, follower, "base_link"))


def tick(node: Any, dt: float = 0.1) -> tuple[float, float]:
    """Advance the clock by dt, run the control timer → the (v, ω) it published."""
    Node.clock.t += dt
    node.timers[0].callback()
    msg = node.publishers["cmd_vel"].messages[-1]
    twist = msg.twist if isinstance(msg, TwistStamped) else msg
    return twist.linear.x, twist.angular.z


def enable(node: Any, flag: bool = True) -> None:
    node.subscriptions["enable"].callback(Bool(flag))


def call_reset(node: Any) -> Trigger.Response:
    return node.services["reset"].callback(Trigger.Request(), Trigger.Response())


# ----------------------------------------------------------------------------------------------------------
# The leader node


def test_scan_subscriptions_use_sensor_data_qos(ros, exported):
    node = leader(ros, exported)
    sub = node.subscriptions["scan"]
    assert sub.msg_type is LaserScan and sub.qos is QOS_SENSOR_DATA
    assert sub.qos.reliability is ReliabilityPolicy.BEST_EFFORT
    assert node.subscriptions["odom"].qos is QOS_SENSOR_DATA and node.subscriptions["follower_pose"].qos is QOS_SENSOR_DATA
    assert node.subscriptions["enable"].msg_type is Bool and node.services["reset"].srv_type is Trigger
    assert [t.period for t in node.timers] == [0.1]
    assert all(d.dynamic_typing for d in node.descriptors.values())
    assert {"shield.enabled", "shield.accel_v", "shield.stale_after"} <= set(node.parameters)
    follower = make_node(ros, "follower", use_tf=False)
    assert follower.subscriptions["scan"].qos is QOS_SENSOR_DATA
    assert "scan" not in make_node(ros, "follower", use_scan=False).subscriptions


def test_twist_stamped_by_default_and_twist_unstamped(ros, exported):
    node = leader(ros, exported)
    assert node.publishers["cmd_vel"].msg_type is TwistStamped
    tick(node)
    msg = node.publishers["cmd_vel"].messages[-1]
    assert isinstance(msg, TwistStamped) and msg.header.frame_id == "base_link"
    assert core.stamp_to_sec(msg.header.stamp) == pytest.approx(Node.clock.t)
    plain = leader(ros, exported, use_stamped=False)
    assert plain.publishers["cmd_vel"].msg_type is Twist
    tick(plain)
    assert isinstance(plain.publishers["cmd_vel"].messages[-1], Twist)


def test_velocity_policy_reads_the_odometry_twist(ros, tmp_path):
    """A policy trained with velocity_obs gets odometry's (v, ω) in its frame; a stale twist stops it."""
    import jax
    import jax.numpy as jnp
    from lfjax_runtime.observation import HEAD_DIM

    from lfjax.env.config import EnvConfig
    from lfjax.learners.networks import QNetwork
    from lfjax.policy import save_policy

    cfg = EnvConfig(velocity_obs=True)
    net = QNetwork(hidden=16, num_layers=1, head_hidden=8)
    params = net.init(jax.random.PRNGKey(0), jnp.zeros((1, cfg.obs_dim)))
    src = save_policy(tmp_path / "seed0" / "policy.msgpack", params, net, 1, cfg)
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "export_policy.py"), "--run", str(src), "--out",
                        str(tmp_path / "out")], capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert r.returncode == 0, r.stderr[-2000:]
    node = leader(ros, tmp_path / "out", **{"shield__enabled": False})
    enable(node)
    now = Node.clock.t
    node.subscriptions["scan"].callback(scan_msg(now))
    node.subscriptions["odom"].callback(odom_msg(now, START, twist=(0.25, -0.5)))
    node.subscriptions["follower_pose"].callback(pose_msg(now, BEHIND, "base_link"))
    tick(node, 0.05)
    assert node.last_decision.acted
    np.testing.assert_allclose(node.core.policy.last_frame[HEAD_DIM:HEAD_DIM + 2], [0.25 / 0.5, -0.5 / 1.0], atol=1e-6)
    Node.clock.t += 1.0  # the twist goes stale with the rest of odometry
    node.subscriptions["scan"].callback(scan_msg(Node.clock.t))
    node.subscriptions["follower_pose"].callback(pose_msg(Node.clock.t, BEHIND, "base_link"))
    node.core.inputs.samples["odom"] = dataclasses.replace(node.core.inputs.samples["odom"], stamp=Node.clock.t)
    assert tick(node, 0.05) == (0.0, 0.0) and "odom_twist" in node.last_decision.status


def test_no_motion_until_enabled_and_zero_when_disabled(ros, exported):
    node = leader(ros, exported, **{"shield__enabled": False})
    for _ in range(3):
        feed_leader(node)
        assert tick(node, 0.05) == (0.0, 0.0)
    assert node.last_decision.status == "disabled (inputs ready)"
    assert node.core.policy.frames is None  # the policy never ran
    enable(node)
    feed_leader(node)
    v, omega = tick(node, 0.05)
    assert [v, omega] in node.core.policy.actions.tolist() and (v, omega) != (0.0, 0.0)
    assert node.last_decision.acted
    enable(node, False)
    feed_leader(node)
    assert tick(node, 0.05) == (0.0, 0.0) and node.last_decision.status.startswith("disabled")
    assert ("info", "disabled") in node.logger.lines
    assert leader(ros, exported, start_enabled=True).core.gate.enabled


def test_estop_stops_at_once_and_latches_until_reset(ros, exported):
    node = leader(ros, exported, start_enabled=True, **{"shield__enabled": False})
    feed_leader(node)
    assert tick(node, 0.05) != (0.0, 0.0)
    n = len(node.publishers["cmd_vel"].messages)
    node.subscriptions["estop"].callback(Bool(True))
    stop = node.publishers["cmd_vel"].messages[n:]  # published from the callback, before any tick
    assert len(stop) == 1 and (stop[0].twist.linear.x, stop[0].twist.angular.z) == (0.0, 0.0)
    enable(node)  # refused while latched
    node.subscriptions["estop"].callback(Bool(False))  # does not release it either
    feed_leader(node)
    assert tick(node, 0.05) == (0.0, 0.0) and node.last_decision.status.startswith("e-stop (latched until reset)")
    assert node.publishers["status"].messages[-1].data.startswith("e-stop")
    assert any("enable refused" in text for _, text in node.logger.lines)
    assert call_reset(node).success and not node.core.gate.estopped and not node.core.gate.enabled
    enable(node)
    feed_leader(node)
    assert tick(node, 0.05) != (0.0, 0.0)


def test_tick_on_scan_steps_on_each_scan_never_faster_than_the_trained_step(ros, exported):
    node = leader(ros, exported, start_enabled=True, tick_on="scan")
    cmds = node.publishers["cmd_vel"].messages
    for k in range(4):  # a 40 Hz LiDAR: a step on every 4th scan only
        Node.clock.t += 0.025
        n = len(cmds)
        feed_leader(node)
        assert len(cmds) - n == (1 if k == 0 else 0)
    Node.clock.t += 0.025
    feed_leader(node)
    assert node.last_tick == pytest.approx(Node.clock.t)  # 0.1 s on: the scan stepped the policy
    n = len(cmds)
    node.timers[0].callback()  # the timer stands aside while scans keep coming
    assert len(cmds) == n
    Node.clock.t += 0.2  # scans stopped: the timer steps in
    node.timers[0].callback()
    assert len(cmds) == n + 1
    with pytest.raises(ValueError, match="tick_on"):
        leader(ros, exported, tick_on="lidar")


def test_arrival_latched_until_reset(ros, exported):
    node = leader(ros, exported, start_enabled=True, **{"shield__enabled": False})
    goal = tuple(node.core.mission.goal) + (0.0,)
    feed_leader(node, pose=goal)
    assert tick(node, 0.05) == (0.0, 0.0) and node.last_decision.status.startswith("arrived")
    for _ in range(3):  # back away from the goal: still latched
        feed_leader(node, pose=START)
        assert tick(node, 0.05) == (0.0, 0.0) and node.core.arrived
    response = call_reset(node)
    assert response.success and "arrival cleared" in response.message
    assert not node.core.arrived and node.core.policy.frames is None and node.core.policy.prev_command == (0.0, 0.0)
    feed_leader(node)
    tick(node, 0.05)
    assert node.last_decision.acted and node.core.policy.frames is not None


def test_reset_service_clears_policy_state_and_shield(ros, exported):
    node = leader(ros, exported, start_enabled=True)
    resets = []
    shield = node.core.gate.shield
    original = shield.reset
    shield.reset = lambda: (resets.append(1), original())[1]
    for _ in range(3):
        feed_leader(node)
        tick(node, 0.1)
    assert node.core.policy.frames is not None
    before = len(resets)
    response = call_reset(node)
    assert response.success and len(resets) == before + 1
    assert node.core.policy.frames is None and node.core.policy.passed is None and node.core.policy.last_action is None
    assert node.core.gate.enabled  # reset does not change enable
    last = node.publishers["cmd_vel"].messages[-1]  # the reset itself published zero
    assert (last.twist.linear.x, last.twist.angular.z) == (0.0, 0.0)


def test_stale_stamps_stop_and_clear_the_frame_stack(ros, exported):
    node = leader(ros, exported, start_enabled=True, **{"shield__enabled": False})
    policy = node.core.policy
    poses = [START, (2.0, 1.75, math.pi / 2), (2.01, 1.8, math.pi / 2 + 0.05)]
    for pose in poses:
        feed_leader(node, pose=pose)
        tick(node, 0.1)
    assert not np.allclose(policy.frames[0], policy.frames[2])  # three different frames stacked
    assert policy.prev_command != (0.0, 0.0)
    # no new message for 0.6 s: every input is stale by its stamp (arrival times play no part)
    for _ in range(6):
        v_omega = tick(node, 0.1)
    assert v_omega == (0.0, 0.0) and "stale" in node.last_decision.status and node.last_decision.warn
    # a message that arrives now but was stamped 0.6 s ago is stale too
    feed_leader(node, t=Node.clock.t - 0.6)
    assert tick(node, 0.0) == (0.0, 0.0) and "stale" in node.last_decision.status
    feed_leader(node, pose=poses[-1])
    resumes = node.core.gate.resumes
    tick(node, 0.0)
    assert node.last_decision.acted and node.core.gate.resumes == resumes + 1
    assert np.array_equal(policy.frames[0], policy.frames[1]) and np.array_equal(policy.frames[1], policy.frames[2])
    assert policy.frames[0][10] == 0.0 and policy.frames[0][11] == 0.0  # the previous command read (0, 0)


def test_future_stamps_refused(ros, exported):
    node = leader(ros, exported, start_enabled=True)
    feed_leader(node)
    node.subscriptions["scan"].callback(scan_msg(Node.clock.t + 1.0))  # a clock 1 s ahead
    assert tick(node, 0.0) == (0.0, 0.0)
    assert "future" in node.last_decision.status and node.last_decision.warn
    assert node.core.inputs.get("scan") is None  # refused, and the older scan dropped with it
    node.subscriptions["scan"].callback(scan_msg(Node.clock.t + 0.05))  # within the 0.1 s tolerance
    tick(node, 0.0)
    assert node.last_decision.acted


def test_scan_frame_mismatch_stops_with_a_throttled_warning(ros, exported):
    node = leader(ros, exported, start_enabled=True, scan_frame="laser")
    feed_leader(node, scan=scan_msg(Node.clock.t, frame="camera_depth"))
    assert tick(node, 0.0) == (0.0, 0.0)
    assert node.last_decision.status == "scan frame 'camera_depth' is not 'laser'"
    for _ in range(5):  # within warn_period (2 s): warned once
        feed_leader(node, scan=scan_msg(Node.clock.t, frame="camera_depth"))
        tick(node, 0.1)
    assert node.logger.lines.count(("warn", node.last_decision.status)) == 1
    for _ in range(20):
        feed_leader(node, scan=scan_msg(Node.clock.t, frame="camera_depth"))
        tick(node, 0.1)
    assert node.logger.lines.count(("warn", node.last_decision.status)) == 2  # again after 2 s
    feed_leader(node, scan=scan_msg(Node.clock.t, frame="laser"))
    tick(node, 0.0)
    assert node.last_decision.acted
    anyframe = leader(ros, exported, start_enabled=True)  # scan_frame "" accepts any
    feed_leader(anyframe, scan=scan_msg(Node.clock.t, frame="whatever"))
    tick(anyframe, 0.0)
    assert anyframe.last_decision.acted


def test_pose_from_tf_with_the_odom_topic_as_fallback(ros, exported):
    node = leader(ros, exported, start_enabled=True, use_tf=True)
    assert isinstance(node.tf_buffer, Buffer) and node.tf_listener.node is node
    tf_pose, odom_pose = (2.0, 1.7, math.pi / 2), (2.5, 1.2, 1.0)
    node.tf_buffer.transforms[("odom", "base_link")] = transform(Node.clock.t, tf_pose)
    feed_leader(node, pose=odom_pose)
    tick(node, 0.05)
    assert node.core.pose_from == "tf" and np.allclose(node.core.pose.value, tf_pose)
    published = node.publishers["leader_pose"].messages[-1]
    assert published.header.frame_id == "odom"
    assert np.allclose(core.pose_of(published.pose), tf_pose)
    assert core.stamp_to_sec(published.header.stamp) == pytest.approx(Node.clock.t - 0.05)  # the pose's own stamp
    # TF stale (its newest transform is 1 s old): the odom topic
    Node.clock.t += 1.0
    feed_leader(node, pose=odom_pose)
    tick(node, 0.05)
    assert node.core.pose_from == "odom" and np.allclose(node.core.pose.value, odom_pose)
    # TF gone (lookup raises): the odom topic
    node.tf_buffer.transforms.clear()
    feed_leader(node, pose=odom_pose)
    tick(node, 0.05)
    assert node.core.pose_from == "odom" and node.last_decision.acted
    # neither: stop
    Node.clock.t += 1.0
    node.subscriptions["scan"].callback(scan_msg(Node.clock.t))
    node.subscriptions["follower_pose"].callback(pose_msg(Node.clock.t, BEHIND, "base_link"))
    assert tick(node, 0.0) == (0.0, 0.0)
    assert node.core.pose is None and node.last_decision.status == "odom is stale (1.05 s old)"
    # an odometry message in another frame than odom_frame is refused
    node.subscriptions["odom"].callback(odom_msg(Node.clock.t, odom_pose, frame="map"))
    assert tick(node, 0.0) == (0.0, 0.0) and node.last_decision.status == "odom frame 'map' is not 'odom'"
    assert leader(ros, exported).tf_buffer is None  # use_tf false


def test_follower_pose_frames(ros, exported):
    node = leader(ros, exported, start_enabled=True, use_tf=True, **{"shield__enabled": False})
    policy = node.core.policy
    feed_leader(node, pose=START, follower=BEHIND)
    tick(node, 0.0)
    base = policy.last_frame.copy()
    # the same follower position given in the odom frame: placed relative to the leader's own pose
    policy.reset()
    follower_odom = core.compose(START, BEHIND)
    node.subscriptions["follower_pose"].callback(pose_msg(Node.clock.t, tuple(follower_odom), "odom"))
    tick(node, 0.0)
    assert np.allclose(policy.last_frame, base, atol=1e-6)
    # in a map frame TF knows (map sits at (1, 0) in base_link)
    policy.reset()
    node.tf_buffer.transforms[("base_link", "map")] = transform(Node.clock.t, (1.0, 0.0, 0.0), "base_link", "map")
    node.subscriptions["follower_pose"].callback(pose_msg(Node.clock.t, (-1.9, 0.0, 0.0), "map"))
    tick(node, 0.0)
    assert np.allclose(policy.last_frame, base, atol=1e-6)
    # in a frame nothing knows: stop
    node.subscriptions["follower_pose"].callback(pose_msg(Node.clock.t, BEHIND, "elsewhere"))
    assert tick(node, 0.0) == (0.0, 0.0) and "no transform from 'elsewhere'" in node.last_decision.status


def test_shield_stops_for_an_obstacle_ahead(ros, exported):
    node = leader(ros, exported, start_enabled=True)
    plain = leader(ros, exported, start_enabled=True, **{"shield__enabled": False})
    assert node.core.gate.shield is not None and plain.core.gate.shield is None
    assert node.parameters["shield.v_max"] == 0.5 and node.parameters["shield.dt"] == 0.1
    close = scan_msg(Node.clock.t, ranges=wall_ahead(0.2))
    for n in (node, plain):
        n.core.policy.act = lambda *args, **kwargs: (0.5, 0.0)  # full speed ahead, whatever the policy says
        feed_leader(n, scan=close)
    v, _ = tick(node, 0.0)
    assert tick(plain, 0.0) == (0.5, 0.0)  # no shield: the command as it is
    d = node.last_decision
    assert v == 0.0 and d.acted and d.asked == (0.5, 0.0) and d.status == "shield: stop_obstacle" and d.warn


def test_narrow_scan_stops_with_the_reason(ros, exported):
    node = leader(ros, exported, start_enabled=True)
    narrow = LaserScan(Header(_stamp(Node.clock.t), "laser"), -math.pi / 4, math.pi / 4, math.pi / 180, 0.05, 5.0,
                       [1.0] * 91)
    feed_leader(node, scan=narrow)
    assert tick(node, 0.0) == (0.0, 0.0) and "does not cover" in node.last_decision.status


def test_leader_needs_a_policy_dir(ros):
    with pytest.raises(ValueError, match="policy_dir"):
        make_node(ros, "leader")


# ----------------------------------------------------------------------------------------------------------
# The follower: the law, and the node


def test_follower_law_hand_case():
    law = FollowerLaw()
    # leader 1.9 m ahead → the target 1.0 m ahead of the follower: e = (1, 0, 0)
    assert point_errors((0.0, 0.0, 0.0), virtual_target((1.9, 0.0, 0.0), 0.9)) == pytest.approx((1.0, 0.0, 0.0))
    assert law.step((0.0, 0.0, 0.0), (1.9, 0.0, 0.0)) == pytest.approx((0.45, 0.0))  # clip(0.8·1, 0, 0.45)
    # e_x 0.3 → 0.35 m: v = 0.8·0.35 + 0.1·(0.35 − 0.3)/0.1 = 0.33
    law.reset()
    assert law.step((0.0, 0.0, 0.0), (1.2, 0.0, 0.0))[0] == pytest.approx(0.24)  # first step: no derivative kick
    assert law.step((0.0, 0.0, 0.0), (1.25, 0.0, 0.0))[0] == pytest.approx(0.33)
    # target to the left: e_θ = atan2(0.2, 0.3); ω = 1.4·e_θ + 0.1·(e_θ − 0)/0.1
    e = point_errors((0.0, 0.0, 0.0), (0.3, 0.2))
    assert e[2] == pytest.approx(math.atan2(0.2, 0.3))
    v, omega = pd_command(e, (0.3, 0.0, 0.0), 0.1, 0.8, 0.1, 1.4, 0.1, 0.45, 1.0)
    assert v == pytest.approx(0.24) and omega == pytest.approx(min(1.4 * e[2] + e[2], 1.0))
    # behind the follower: v clipped at 0, ω at −1 (atan2 is four-quadrant)
    assert pd_command(point_errors((0, 0, 0), (-1.0, -0.1)), (-1.0, -0.1, -3.0), 0.1, 0.8, 0.1, 1.4, 0.1, 0.45, 1.0)[0] == 0.0
    # the dead-band: within 1e-4 m of the target the angle error is 0
    assert point_errors((0.0, 0.0, 0.0), (0.0, 5e-5))[2] == 0.0
    assert point_errors((0.0, 0.0, 0.0), (0.0, 2e-4))[2] == pytest.approx(math.pi / 2)


def test_follower_law_matches_lfjax():
    jnp = pytest.importorskip("jax.numpy")
    from lfjax.env import follower as fol

    rng = np.random.default_rng(0)
    prev = np.zeros(3)
    for _ in range(200):
        f, lpose = rng.uniform([-2, -2, -math.pi], [2, 2, math.pi]), rng.uniform([-2, -2, -math.pi], [2, 2, math.pi])
        want = np.asarray(fol.target_errors(jnp.asarray(f), jnp.asarray(lpose), 0.9), np.float64)
        got = np.array(point_errors(f, virtual_target(lpose, 0.9)))
        assert np.allclose(got, want, atol=1e-5)
        wv, ww = fol.pd_command(jnp.asarray(want), jnp.asarray(prev), 0.1, 0.8, 0.1, 1.4, 0.1, 0.45, 1.0)
        gv, gw = pd_command(got, prev, 0.1, 0.8, 0.1, 1.4, 0.1, 0.45, 1.0)
        assert abs(gv - float(wv)) < 1e-4 and abs(gw - float(ww)) < 1e-4
        prev = got
    assert fol.HEADING_DEADBAND == 1e-4


def test_path_follower_law_matches_lfjax():
    """The path-following law's geometry is lfjax's `leader` topology's: the same point along a polyline, the
    same breadcrumb spacing; on a straight path its target is the paper law's."""
    jnp = pytest.importorskip("jax.numpy")
    from lfjax_runtime import follower as rt_fol

    from lfjax.env import config as lf_env
    from lfjax.env import follower as fol

    assert rt_fol.TRAIL_SPACING == lf_env.TRAIL_SPACING
    assert rt_fol.PathFollowerLaw().crumbs == lf_env.EnvConfig(follower_topology="leader").trail_length
    rng = np.random.default_rng(1)
    for _ in range(200):
        pts = np.cumsum(rng.uniform(-0.4, 0.4, (rng.integers(2, 7), 2)), 0)
        s = float(rng.uniform(-0.2, 3.0))
        want = np.asarray(fol.point_along_path(jnp.asarray(pts, jnp.float32), s), np.float64)
        assert np.allclose(rt_fol.point_along_path(pts.tolist(), s), want, atol=1e-5), (pts, s)
    straight, paper = rt_fol.PathFollowerLaw(), rt_fol.FollowerLaw()
    leader, follower = (2.0, 1.0, 0.0), (1.1, 1.0, 0.0)  # the follower d_des behind, as at reset
    assert straight.step(follower, leader) == paper.step(follower, leader)


def feed_follower(node: Any, own: tuple, leader_pose: tuple, t: float | None = None, scan: LaserScan | None = None):
    now = Node.clock.t if t is None else t
    node.subscriptions["odom"].callback(odom_msg(now, own))
    node.subscriptions["leader_pose"].callback(pose_msg(now, leader_pose, "odom"))
    if "scan" in node.subscriptions:
        node.subscriptions["scan"].callback(scan if scan is not None else scan_msg(now))


def test_follower_node(ros):
    node = make_node(ros, "follower", use_tf=False, **{"shield__enabled": False})
    assert node.publishers["cmd_vel"].msg_type is TwistStamped and node.name == "lfjax_follower"
    feed_follower(node, (0.0, 0.0, 0.0), (1.2, 0.0, 0.0))
    assert tick(node, 0.0) == (0.0, 0.0) and node.last_decision.status == "disabled (inputs ready)"
    enable(node)
    feed_follower(node, (0.0, 0.0, 0.0), (1.2, 0.0, 0.0))
    assert tick(node, 0.1) == pytest.approx((0.24, 0.0))
    feed_follower(node, (0.0, 0.0, 0.0), (1.25, 0.0, 0.0))
    assert tick(node, 0.1) == pytest.approx((0.33, 0.0))
    # stale leader pose → stop; after the pause the derivative starts again from 0
    tick(node, 0.6)
    assert "is stale" in node.last_decision.status and node.last_decision.v == 0.0
    feed_follower(node, (0.0, 0.0, 0.0), (1.25, 0.0, 0.0))
    assert tick(node, 0.0) == pytest.approx((0.28, 0.0))
    # reset clears the PD state
    feed_follower(node, (0.0, 0.0, 0.0), (1.3, 0.0, 0.0))
    tick(node, 0.1)
    assert call_reset(node).success and node.core.law.prev_errors is None
    # its own pose goes out as `pose` (for the leader's follower_pose)
    assert node.publishers["pose"].messages[-1].header.frame_id == "odom"
    # a future-stamped leader pose is refused; the node stops
    node.subscriptions["leader_pose"].callback(pose_msg(Node.clock.t + 1.0, (1.3, 0.0, 0.0), "odom"))
    assert tick(node, 0.0) == (0.0, 0.0) and "future" in node.last_decision.status
    # the leader pose in a frame TF cannot place: stop
    node.subscriptions["leader_pose"].callback(pose_msg(Node.clock.t, (1.3, 0.0, 0.0), "leader/odom"))
    assert tick(node, 0.0) == (0.0, 0.0) and "no transform" in node.last_decision.status
    unstamped = make_node(ros, "follower", use_stamped=False, leader_source="odom")
    assert unstamped.publishers["cmd_vel"].msg_type is Twist and unstamped.subscriptions["leader_odom"].msg_type is Odometry


def test_follower_shield_and_tf(ros):
    node = make_node(ros, "follower", start_enabled=True, use_tf=True)
    node.tf_buffer.transforms[("odom", "base_link")] = transform(Node.clock.t, (0.0, 0.0, 0.0))
    node.subscriptions["leader_pose"].callback(pose_msg(Node.clock.t, (1.9, 0.0, 0.0), "odom"))
    node.subscriptions["scan"].callback(scan_msg(Node.clock.t, ranges=wall_ahead(0.2)))
    v, _ = tick(node, 0.0)
    assert node.core.pose is not None and node.last_decision.acted and v == 0.0  # the law says 0.45
    assert node.core.law.last_errors[0] == pytest.approx(1.0)


def test_shield_parameters_reach_the_shield(ros):
    """Every ShieldConfig field is a `shield.<field>` parameter; a robot without a LiDAR is clipped and
    rate-limited, not stopped."""
    from lfjax_runtime import ShieldConfig

    node = make_node(ros, "follower", start_enabled=True, use_tf=False, use_scan=False, **{"shield__accel_v": 0.5})
    fields = {f.name for f in dataclasses.fields(ShieldConfig)}
    assert {f"shield.{name}" for name in fields} <= set(node.parameters)
    config = node.core.gate.shield.config
    assert config.accel_v == 0.5 and config.v_max == 0.45 and config.omega_max == 1.0 and config.dt == 0.1
    feed_follower(node, (0.0, 0.0, 0.0), (1.9, 0.0, 0.0))  # the law asks 0.45 m/s
    assert tick(node, 0.0) == pytest.approx((0.05, 0.0))  # 0 + accel_v·dt
    d = node.last_decision
    assert d.asked == pytest.approx((0.45, 0.0)) and d.shield == "rate_limited" and d.status == "driving"
    assert tick(node, 0.0)[0] == pytest.approx(0.10)  # and so on, up to what the law asks


def test_follower_closes_in_behind_a_moving_leader(ros):
    """A closed loop on a unicycle: the leader drives straight at 0.3 m/s; the follower settles d_des behind."""
    node = make_node(ros, "follower", start_enabled=True, use_tf=False, use_scan=False, **{"shield__enabled": False})
    lead, own = np.array([1.5, 0.3, 0.0]), np.array([0.0, 0.0, 0.0])
    for _ in range(300):
        feed_follower(node, tuple(own), tuple(lead))
        v, omega = tick(node, 0.1)
        own = own + [v * 0.1 * math.cos(own[2] + omega * 0.05), v * 0.1 * math.sin(own[2] + omega * 0.05), omega * 0.1]
        lead = lead + [0.03, 0.0, 0.0]
    gap = core.relative(lead, own)  # steady state: 0.8·e_x = 0.3 m/s, so e_x = 0.375 m behind the target
    assert gap[0] == pytest.approx(-0.9 - 0.3 / 0.8, abs=0.02) and abs(gap[1]) < 0.02 and abs(gap[2]) < 0.02


def test_delay_line():
    from lfjax_ros2.follower import DelayLine

    line = DelayLine(2)
    assert [line.push(i) for i in range(5)] == [0, 0, 0, 1, 2]
    line.clear()
    assert line.push(9) == 9 and DelayLine(0).push(3) == 3


# ----------------------------------------------------------------------------------------------------------
# The launch file and the package


class LaunchDescription:
    def __init__(self, entities: list) -> None:
        self.entities = list(entities)


class DeclareLaunchArgument:
    def __init__(self, name: str, default_value: str = "", description: str = "") -> None:
        self.name, self.default_value, self.description = name, default_value, description


class OpaqueFunction:
    def __init__(self, function: Any, args: Any = None, kwargs: Any = None) -> None:
        self.function = function


class LaunchConfiguration:
    def __init__(self, name: str) -> None:
        self.name = name

    def perform(self, context: Any) -> str:
        return context.launch_configurations[self.name]


class LaunchNode:
    def __init__(self, **kwargs: Any) -> None:
        self.kwargs = kwargs


def test_launch_file_declares_both_nodes(monkeypatch):
    for name, mod in {
        "launch": _module("launch", LaunchDescription=LaunchDescription),
        "launch.actions": _module("launch.actions", DeclareLaunchArgument=DeclareLaunchArgument,
                                  OpaqueFunction=OpaqueFunction),
        "launch.substitutions": _module("launch.substitutions", LaunchConfiguration=LaunchConfiguration),
        "launch_ros": _module("launch_ros"),
        "launch_ros.actions": _module("launch_ros.actions", Node=LaunchNode),
    }.items():
        monkeypatch.setitem(sys.modules, name, mod)
    spec = importlib.util.spec_from_file_location("leader_follower_launch", PKG / "launch" / "leader_follower.launch.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    desc = mod.generate_launch_description()
    args = {e.name: e.default_value for e in desc.entities if isinstance(e, DeclareLaunchArgument)}
    assert {"policy_dir", "gap_centre", "door_centre", "gap_width", "door_width", "odom_origin", "leader_odom_frame",
            "leader_base_frame", "follower_odom_frame", "leader_scan_topic", "leader_cmd_vel_topic",
            "follower_cmd_vel_topic", "enable_topic", "use_stamped", "start_enabled"} <= set(args)
    [opaque] = [e for e in desc.entities if isinstance(e, OpaqueFunction)]
    context = SimpleNamespace(launch_configurations={**args, "policy_dir": "exported/pqn_seed0",
                                                     "gap_centre": "[3.5, 4.0]", "leader_scan_topic": "/leader/front_scan"})
    lead, follow = opaque.function(context)
    assert (lead.kwargs["executable"], follow.kwargs["executable"]) == ("leader", "follower")
    assert lead.kwargs["package"] == follow.kwargs["package"] == "lfjax_ros2"
    assert (lead.kwargs["namespace"], follow.kwargs["namespace"]) == ("leader", "follower")
    p = lead.kwargs["parameters"][0]
    assert p["policy_dir"] == "exported/pqn_seed0" and p["gap_centre"] == [3.5, 4.0] and p["door_width"] == 1.0
    assert p["start_enabled"] is False and p["use_stamped"] is True and p["shield.enabled"] is True
    assert "goal" not in p and "waypoints" not in p  # empty lists left to the node's defaults
    remap = dict(lead.kwargs["remappings"])
    assert remap["scan"] == "/leader/front_scan" and remap["follower_pose"] == "/follower/pose"
    assert remap["enable"] == dict(follow.kwargs["remappings"])["enable"] == "/lfjax/enable"
    assert dict(follow.kwargs["remappings"])["leader_pose"] == "/leader/leader_pose"
    assert follow.kwargs["parameters"][0]["use_scan"] is True and follow.kwargs["parameters"][0]["delay_steps"] == 0
    # every parameter the launch file sets is one the node declares
    from lfjax_ros2 import follower, leader, ros

    assert set(p) - {"use_sim_time"} <= set(ros.COMMON_DEFAULTS) | set(leader.leader_defaults())
    assert set(follow.kwargs["parameters"][0]) - {"use_sim_time"} <= set(ros.COMMON_DEFAULTS) | set(follower.follower_defaults())


def test_package_files():
    xml = ET.parse(PKG / "package.xml").getroot()
    assert xml.get("format") == "3" and xml.findtext("name") == "lfjax_ros2"
    assert xml.find("export/build_type").text == "ament_python"
    deps = {e.text for e in xml.findall("exec_depend")}
    assert {"rclpy", "std_msgs", "std_srvs", "geometry_msgs", "sensor_msgs", "nav_msgs", "tf2_ros", "python3-numpy"} <= deps
    assert (PKG / "resource" / "lfjax_ros2").is_file() and "install_scripts" in (PKG / "setup.cfg").read_text()
    tree = ast.parse((PKG / "setup.py").read_text())
    text = ast.unparse(tree)
    for script, target in (("leader", "leader:main"), ("follower", "follower:main")):
        assert f"{script} = {{PACKAGE}}.{target}" in text
    from lfjax_ros2 import follower, leader

    assert callable(leader.main) and callable(follower.main)
    # ROS is imported in one module only; the package never imports jax or lfjax
    for path in (PKG / "lfjax_ros2").glob("*.py"):
        imports = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                imports |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.module:
                imports.add(node.module.split(".")[0])
        assert not imports & {"jax", "lfjax", "flax"}, path.name
        if path.name != "ros.py":
            assert not imports & {"rclpy", "tf2_ros", "geometry_msgs", "sensor_msgs", "nav_msgs", "std_msgs",
                                  "std_srvs", "rcl_interfaces"}, path.name
    assert 'numpy>=1.21"' in (ROOT / "runtime" / "pyproject.toml").read_text()


def test_core_helpers():
    inputs = core.Inputs(timeout=0.5, future_tolerance=0.1)
    assert inputs.problem("scan", 10.0) == "waiting for scan"
    header = Header(_stamp(9.8), "laser")
    assert inputs.offer("scan", 1, header, 10.0, "laser") is None and inputs.problem("scan", 10.0) is None
    assert inputs.problem("scan", 10.31) == "scan is stale (0.51 s old)"
    assert inputs.offer("scan", 2, Header(_stamp(10.2), "laser"), 10.0) == "scan refused: stamped 0.200 s in the future"
    assert inputs.get("scan") is None and "future" in inputs.problem("scan", 10.0)
    assert np.allclose(core.relative((1.0, 1.0, math.pi / 2), (1.0, 2.0, math.pi)), (1.0, 0.0, math.pi / 2))
    assert np.allclose(core.compose((1.0, 1.0, math.pi / 2), (1.0, 0.0, 0.0)), (1.0, 2.0, math.pi / 2))
    report = core.StatusReport(period=1.0)
    assert report(core.Decision(0, 0, "a"), 0.0) == ("info", "a") and report(core.Decision(0, 0, "a"), 0.1) is None
    assert report(core.Decision(0, 0, "b", warn=True), 0.2) == ("warn", "b")
    assert report(core.Decision(0, 0, "b", warn=True), 0.5) is None
    assert report(core.Decision(0, 0, "b", warn=True), 1.3) == ("warn", "b")


def test_standin_install_puts_back_sys_modules():
    before = {name: sys.modules.get(name) for name in standin.modules()}
    with standin.install() as ros:
        assert sys.modules["rclpy.node"].Node is standin.Node and ros.Node is standin.Node
        assert ros.tf2_ros.Buffer is Buffer and standin.Node.clock.t == 100.0
        with pytest.raises(AssertionError):
            Time(2**31, 0)  # rclpy's ranges: sec int32, nanosec uint32
    assert {name: sys.modules.get(name) for name in before} == before


# ----------------------------------------------------------------------------------------------------------
# Faults the fuzz found (tests/support/fuzz_nodes.py; each failed before its fix), and the fuzz itself


def _with_orientation(msg: Any, q: tuple) -> Any:
    pose = msg.pose.pose if isinstance(msg, Odometry) else msg.pose
    pose.orientation = Quaternion(*q)
    return msg


def test_poses_that_are_not_finite_or_not_unit_quaternions_are_refused(ros, exported):
    """A zero or scaled quaternion gave a wrong heading (atan2 of a non-unit quaternion) and the node drove on
    it; a NaN pose reached the follower's law (and, without a shield, the motors)."""
    node = leader(ros, exported, start_enabled=True)
    now = Node.clock.t
    feed_leader(node)
    for q, why in (((0.0, 0.0, 0.0, 0.0), "unit quaternion"), ((0.0, 0.0, 7.07, 7.07), "unit quaternion"),
                   ((0.0, 0.0, math.nan, 1.0), "not finite")):
        node.subscriptions["odom"].callback(_with_orientation(odom_msg(now, START), q))
        assert tick(node, 0.0) == (0.0, 0.0) and why in node.last_decision.status and node.last_decision.warn
    node.subscriptions["odom"].callback(odom_msg(now, (math.nan, 1.7, 0.0)))
    assert tick(node, 0.0) == (0.0, 0.0) and "odom refused: pose is not finite" in node.last_decision.status
    q = _quat(START[2])
    near = tuple(1.004 * c for c in (q.x, q.y, q.z, q.w))  # |q|² = 1.008: within tf2's tolerance
    node.subscriptions["odom"].callback(_with_orientation(odom_msg(now, START), near))
    tick(node, 0.0)
    assert node.last_decision.acted
    node.subscriptions["follower_pose"].callback(pose_msg(now, (math.inf, 0.0, 0.0), "base_link"))
    assert tick(node, 0.0) == (0.0, 0.0) and "follower_pose refused" in node.last_decision.status
    follower = make_node(ros, "follower", start_enabled=True, use_tf=False, use_scan=False, **{"shield__enabled": False})
    feed_follower(follower, (0.0, 0.0, 0.0), (1.9, 0.0, 0.0))
    assert tick(follower, 0.0)[0] > 0
    follower.subscriptions["leader_pose"].callback(_with_orientation(pose_msg(now, (1.9, 0.0, 0.0), "odom"), (0, 0, 0, 0)))
    assert tick(follower, 0.0) == (0.0, 0.0) and "leader_pose refused" in follower.last_decision.status
    follower.subscriptions["leader_pose"].callback(pose_msg(now, (1.9, math.nan, 0.0), "odom"))
    assert tick(follower, 0.0) == (0.0, 0.0) and "not finite" in follower.last_decision.status


def test_the_shield_refuses_a_scan_whose_ranges_do_not_fit_its_header(ros, exported):
    """The node did not pass angle_max to the shield: a truncated scan (400 of its 541 rays, still covering
    ±60°) was used as if whole."""
    node = leader(ros, exported, start_enabled=True)
    feed_leader(node)
    tick(node, 0.0)
    assert node.last_decision.acted and node.core.inputs.get("scan").value.angle_max == pytest.approx(FOV / 2)
    feed_leader(node, scan=scan_msg(Node.clock.t, ranges=[math.inf] * 400))
    assert tick(node, 0.0) == (0.0, 0.0) and node.last_decision.status == "shield: stop_invalid_scan"


def test_the_follower_without_a_shield_never_publishes_a_non_finite_command(ros):
    """Finite poses so far apart that their difference overflows made the PD law return NaN, which went to
    the motors when the shield was off."""
    node = make_node(ros, "follower", start_enabled=True, use_tf=False, use_scan=False, **{"shield__enabled": False})
    feed_follower(node, (-1.7e308, 0.0, 0.0), (1.7e308, 0.0, 0.0))
    assert tick(node, 0.0) == (0.0, 0.0)
    assert "is not finite" in node.last_decision.status and node.last_decision.warn and node.core.gate.paused


def test_the_leader_without_a_shield_stops_for_a_scan_with_nan_angles(ros, exported):
    """resample_scan let NaN ray angles through (NaN gaps compare as covering every beam): the leader drove on
    a scan whose angle_min was NaN."""
    node = leader(ros, exported, start_enabled=True, **{"shield__enabled": False})
    scan = scan_msg(Node.clock.t)
    scan.angle_min = math.nan
    feed_leader(node, scan=scan)
    assert tick(node, 0.0) == (0.0, 0.0) and "angle_min must be finite" in node.last_decision.status


def test_the_leader_stops_rather_than_act_on_a_non_finite_observation(ros, exported):
    """A follower 1e300 m away made the leader–follower distance inf and the Q-values NaN; argmax then
    picked action 0 (turn in place at full rate)."""
    node = leader(ros, exported, start_enabled=True, **{"shield__enabled": False})
    feed_leader(node, follower=(1e300, 0.0, 0.0))
    with np.errstate(all="ignore"):
        assert tick(node, 0.0) == (0.0, 0.0)
    assert "observation is not finite" in node.last_decision.status and not node.last_decision.acted


def _load_script(name: str) -> Any:
    spec = importlib.util.spec_from_file_location(name, ROOT / "scripts" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


from support import fuzz_nodes  # noqa: E402  (tests/support/: the fuzz scripts/fuzz_nodes.py runs)


@pytest.fixture(scope="module")
def fuzz_policies(tmp_path_factory) -> dict:
    """results/exported/pqn_seed0 and pqn_dynamics_seed0, exported into a temporary folder when missing."""
    return fuzz_nodes.policy_dirs(tmp_path_factory.mktemp("fuzz_policies"))


def test_nodes_keep_their_promises_under_fuzzing(fuzz_policies):
    """The fuzz's checks (scripts/fuzz_nodes.py) as a hypothesis property: a drawn node (leader or follower, drawn
    parameters) through up to 40 drawn generator steps (rounds of messages and a tick, single messages,
    ticks, enable, reset, TF changes, clock jumps; each with a drawn fault rate)."""
    from hypothesis import HealthCheck, given, settings

    @settings(max_examples=250, deadline=None, database=None, suppress_health_check=list(HealthCheck))
    @given(fuzz_nodes.episode_strategy(max_steps=40))
    def run(case: tuple) -> None:
        spec, events = case
        with standin.install() as ros, np.errstate(all="ignore"):
            tally = fuzz_nodes.run_episode(spec, events, ros, fuzz_policies)
        assert tally.failures() == 0, json.dumps(tally.first, indent=1, default=str)[:3000]

    run()


def test_fuzz_script_writes_its_record(tmp_path, fuzz_policies):
    out = tmp_path / "fuzz_nodes.json"
    with np.errstate(all="ignore"):
        assert _load_script("fuzz_nodes").main(["--examples", "1500", "--seed", "3", "--out", str(out)]) == 0
    rec = json.loads(out.read_text())
    assert rec["command"].startswith("python scripts/fuzz_nodes.py") and rec["git_commit"] and rec["cpu"]
    assert rec["inputs"] == 1500 and rec["ticks"] > 0 and all(rec[k] == 0 for k in fuzz_nodes.CHECKS)
    assert set(rec["stops"]) and rec["commands_published"] >= rec["ticks"]
