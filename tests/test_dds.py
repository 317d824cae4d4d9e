"""The ROS 2 nodes on a real wire: Cyclone DDS between OS processes on the loopback, a random domain id.

Covered: every message type the nodes use is byte-equal to rosbags' independent ROS 2 Humble serialiser (and
reads back), the service types carry rmw_cyclonedds' request header in front of the ROS payload; `--ros-args`
values, name resolution and remaps as ROS 2 reads them; the TF buffer composes chains (checked against plain 2D
geometry) and refuses frames it cannot join; and, with the leader and the follower each in its own process:
`cmd_vel` at 10 Hz within the action limits, `leader_pose` reaching the follower, which drives behind it,
disable and the latched e-stop stopping within one period, `reset` over the service, an MCAP record of what a
node took in and sent, and a node killed with SIGKILL and started again picking up again.
"""

from __future__ import annotations

import math
import random
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
for path in (ROOT / "runtime", ROOT / "runtime" / "ros2"):
    if str(path) not in sys.path:
        sys.path.insert(0, str(path))

pytest.importorskip("cyclonedds")
rosbags_typesys = pytest.importorskip("rosbags.typesys")

from lfjax_ros2 import dds_args, dds_msgs, dds_tf  # noqa: E402
from lfjax_ros2.core import fill_pose, pose_of_transform  # noqa: E402
from lfjax_ros2.probe import Probe, launch  # noqa: E402

STORE = rosbags_typesys.get_typestore(rosbags_typesys.Stores.ROS2_HUMBLE)


# ----------------------------------------------------------------------------------------------------------
# Bytes: the DDS types against rosbags


def sample_values(type_name: str, rng: random.Random) -> dict[str, Any]:
    """Drawn field values for a ROS 2 type, from rosbags' definition of it (float32 values exact in float32)."""
    _, fields = STORE.fielddefs[type_name]
    return {name: _draw(desc, rng) for name, desc in fields}


def _draw(desc: Any, rng: random.Random) -> Any:
    kind, spec = desc
    if kind.name == "BASE":
        base = spec[0]
        if base == "string":
            return rng.choice(["", "odom", "leader/base_link", "laser_frame_ü"])
        if base == "bool":
            return rng.random() < 0.5
        if base.startswith("float"):
            return rng.randint(-4000, 4000) / 8.0
        if base.startswith("uint"):
            return rng.randint(0, 2**31)
        return rng.randint(-(2**30), 2**30)
    if kind.name == "NAME":
        return sample_values(spec, rng)
    inner, length = spec
    n = length if kind.name == "ARRAY" else rng.randint(0, 4)
    return [_draw(inner, rng) for _ in range(n)]


def build(type_name: str, values: dict[str, Any], make: Any, array: Any) -> Any:
    """A message of `type_name` from drawn values, through rosbags' definition of it: `make(type_name, fields)`
    builds each (sub)message, `array(base, values)` each sequence or array of a primitive type."""
    _, fields = STORE.fielddefs[type_name]
    out = {}
    for name, (kind, spec) in fields:
        v = values[name]
        if kind.name == "NAME":
            v = build(spec, v, make, array)
        elif kind.name in ("SEQUENCE", "ARRAY"):
            inner_kind, inner = spec[0]
            v = [build(inner, item, make, array) for item in v] if inner_kind.name == "NAME" else array(inner[0], v)
        out[name] = v
    return make(type_name, out)


def to_rosbags(type_name: str, values: dict[str, Any]) -> Any:
    dtype = lambda base: {"float32": np.float32, "float64": np.float64}.get(base, np.int64)  # noqa: E731
    return build(type_name, values, lambda t, f: STORE.types[t](**f), lambda base, v: np.asarray(v, dtype(base)))


def to_idl(type_name: str, values: dict[str, Any]) -> Any:
    return build(type_name, values, lambda t, f: dds_msgs.MESSAGES[t](**f), lambda base, v: v)


@pytest.mark.parametrize("type_name", sorted(dds_msgs.MESSAGES))
def test_dds_types_are_byte_equal_to_rosbags(type_name):
    rng = random.Random(type_name)
    for _ in range(5):
        values = sample_values(type_name, rng)
        ours = to_idl(type_name, values).serialize()
        theirs = bytes(STORE.serialize_cdr(to_rosbags(type_name, values), type_name))
        assert ours[:4] == b"\x00\x01\x00\x00"  # XCDR1, little-endian: what rmw_cyclonedds writes
        assert ours == theirs
        assert dds_msgs.MESSAGES[type_name].deserialize(theirs) == to_idl(type_name, values)


def test_service_types_carry_the_request_header_before_the_ros_payload():
    from rosbags.typesys import get_types_from_msg

    store = rosbags_typesys.get_typestore(rosbags_typesys.Stores.ROS2_HUMBLE)
    store.register(get_types_from_msg("uint8 structure_needs_at_least_one_member", "std_srvs/msg/TriggerRequest"))
    store.register(get_types_from_msg("bool success\nstring message", "std_srvs/msg/TriggerResponse"))
    header = (0x1122334455667788).to_bytes(8, "little") + (7).to_bytes(8, "little", signed=True)
    req = dds_msgs.Trigger_Request(client_guid=0x1122334455667788, sequence=7).serialize()
    ros_req = bytes(store.serialize_cdr(store.types["std_srvs/msg/TriggerRequest"](0), "std_srvs/msg/TriggerRequest"))
    assert req == ros_req[:4] + header + ros_req[4:]
    res = dds_msgs.Trigger_Response(client_guid=0x1122334455667788, sequence=7, success=True, message="reset").serialize()
    ros_res = bytes(store.serialize_cdr(store.types["std_srvs/msg/TriggerResponse"](True, "reset"),
                                        "std_srvs/msg/TriggerResponse"))
    assert res == ros_res[:4] + header + ros_res[4:]


# ----------------------------------------------------------------------------------------------------------
# Arguments, names, TF


def test_ros_args_are_read_as_ros2_reads_them():
    args = dds_args.parse_ros_args(["prog", "--ros-args", "-p", "policy_dir:=/a b", "-p", "start_enabled:=true",
                               "-p", "gap_centre:=[4.0, 4]", "-p", "delay_steps:=3", "-p", "d_des:=0.9",
                               "-p", "name:='007'", "-r", "__ns:=/robot1", "-r", "scan:=/front/scan", "--", "x"])
    assert args.params == {"policy_dir": "/a b", "start_enabled": True, "gap_centre": [4.0, 4], "delay_steps": 3,
                           "d_des": 0.9, "name": "007"}
    assert args.namespace == "/robot1" and args.remaps == {"scan": "/front/scan"}
    assert dds_args.parse_value("[]") == [] and dds_args.parse_value("False") is False and dds_args.parse_value("1e-3") == 1e-3
    with pytest.raises(ValueError, match="--ros-args"):
        dds_args.parse_ros_args(["--ros-args", "-p", "no_value"])
    assert dds_args.resolve_name("scan", "/robot1", "n") == "/robot1/scan"
    assert dds_args.resolve_name("/lfjax/enable", "/robot1", "n") == "/lfjax/enable"
    assert dds_args.resolve_name("~/status", "/", "leader") == "/leader/status"
    assert dds_args.resolve_name("scan", "/robot1", "n", {"scan": "/front/scan"}) == "/front/scan"
    assert dds_args.resolve_name("leader_pose", "/f", "n", {"/f/leader_pose": "/l/leader_pose"}) == "/l/leader_pose"


def _tf(parent: str, child: str, x: float, y: float, yaw: float, sec: int) -> Any:
    t = dds_msgs.TransformStamped(child_frame_id=child)
    t.header.frame_id, t.header.stamp = parent, dds_msgs.Time(sec, 0)
    pose = fill_pose(dds_msgs.Pose(), (x, y, yaw))
    t.transform = dds_msgs.Transform(dds_msgs.Vector3(pose.position.x, pose.position.y, 0.0), pose.orientation)
    return t


def _compose(a: tuple, b: tuple) -> np.ndarray:
    c, s = math.cos(a[2]), math.sin(a[2])
    return np.array([a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], math.remainder(a[2] + b[2], math.tau)])


def test_tf_buffer_composes_chains_and_refuses_unjoined_frames():
    buf = dds_tf.Buffer()
    buf.set_transform(_tf("map", "odom", 1.0, 2.0, 0.5, 0), static=True)
    buf.set_transform(_tf("odom", "base_link", 0.3, -0.2, 1.2, 10))
    buf.set_transform(_tf("base_link", "laser", 0.1, 0.0, math.pi, 12))
    buf.set_transform(_tf("map", "follower/odom", -1.0, 0.0, -0.3, 11))
    got = buf.lookup_transform("map", "laser")
    want = _compose(_compose((1.0, 2.0, 0.5), (0.3, -0.2, 1.2)), (0.1, 0.0, math.pi))
    np.testing.assert_allclose(pose_of_transform(got.transform)[:2], want[:2], atol=1e-9)
    assert math.isclose(math.remainder(pose_of_transform(got.transform)[2] - want[2], math.tau), 0.0, abs_tol=1e-9)
    assert got.header.stamp.sec == 10  # the oldest non-static link
    back = buf.lookup_transform("laser", "map")  # the inverse, through the same chain
    p = _compose(tuple(pose_of_transform(got.transform)), tuple(pose_of_transform(back.transform)))
    np.testing.assert_allclose(p, 0.0, atol=1e-9)
    cross = buf.lookup_transform("follower/odom", "base_link")  # through the common ancestor map
    want = np.linalg.solve(np.array([[math.cos(-0.3), -math.sin(-0.3)], [math.sin(-0.3), math.cos(-0.3)]]),
                           _compose((1.0, 2.0, 0.5), (0.3, -0.2, 1.2))[:2] - np.array([-1.0, 0.0]))
    np.testing.assert_allclose(pose_of_transform(cross.transform)[:2], want, atol=1e-9)
    with pytest.raises(dds_tf.TransformException, match="does not exist"):
        buf.lookup_transform("map", "nowhere")
    buf.set_transform(_tf("world", "island", 0, 0, 0, 1))
    with pytest.raises(dds_tf.TransformException, match="not connected"):
        buf.lookup_transform("map", "island")


# ----------------------------------------------------------------------------------------------------------
# Processes on the wire


def domain() -> int:
    return random.SystemRandom().randint(1, 100)


LEADER, FOLLOWER_BEHIND = (2.0, 1.7, math.pi / 2), (2.0, 0.5, math.pi / 2)


def _stop(*procs: subprocess.Popen) -> None:
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
    for p in procs:
        try:
            p.wait(10)
        except subprocess.TimeoutExpired:
            p.kill()


def test_leader_and_follower_on_the_wire(exported, tmp_path):
    from mcap_ros2.reader import read_ros2_messages

    dom, log, bag = domain(), tmp_path / "nodes.log", tmp_path / "leader.mcap"
    leader = launch("leader", dom, "/leader", remaps={"follower_pose": "/follower/pose"}, log=log,
                    policy_dir=exported, start_enabled=True, use_tf=False, record=bag)
    follower = launch("follower", dom, "/follower", remaps={"leader_pose": "/leader/leader_pose"}, log=log,
                      start_enabled=True, use_tf=False, use_scan=False)
    lp, fp = Probe(dom, "/leader"), Probe(dom, "/follower", own_pose="pose")
    try:
        assert lp.wait_for(lambda: len(lp.commands) > 0, 20) and fp.wait_for(lambda: len(fp.commands) > 0, 20), \
            log.read_text()
        def drive_both(seconds: float) -> None:  # both robots' drivers: the leader's scan and odometry, the follower's
            end = time.monotonic() + seconds
            while time.monotonic() < end:
                lp.publish_inputs(LEADER, None)
                fp.publish_inputs(FOLLOWER_BEHIND, None)
                lp.context.spin_for(0.05)
                fp.context.spin_for(0.05)

        drive_both(3.0)
        t_end = time.time()
        recent = [c for c in lp.commands if c[3] > t_end - 2.0]  # by the node's own stamps: its rate, not ours
        gaps = np.diff([c[3] for c in recent])
        assert 16 <= len(recent) <= 24 and abs(np.median(gaps) - 0.1) < 0.02, (len(recent), gaps)  # 10 Hz
        assert all(abs(v) <= 0.5 + 1e-6 and abs(w) <= 1.0 + 1e-6 for _, v, w, _ in lp.commands)
        assert any(v > 0.05 for _, v, _, _ in recent), lp.statuses  # the policy drives
        assert fp.poses and lp.poses  # each node's pose reached the wire; the follower's reached the leader:
        assert lp.statuses[-1][1] == "driving", (lp.statuses, log.read_text())
        f_recent = [c for c in fp.commands if c[0] > t_end - 1.0]
        assert f_recent and all(v > 0.05 for _, v, _, _ in f_recent), fp.statuses  # 1.2 m behind: it closes up

        # Disable the leader: zero within one period (the node publishes it from the callback, not at the next
        # tick; one period is the bound asked), and zero after.
        sent = time.time()
        lp.enable(False)
        lp.drive(LEADER, None, 0.5)
        after = [c for c in lp.commands if c[0] > sent]
        first_zero = next(c for c in after if c[1] == 0.0 and c[2] == 0.0)
        assert first_zero[3] - sent <= 0.1 and all(c[1] == 0.0 and c[2] == 0.0 for c in after if c[0] >= first_zero[0])

        sent = time.time()  # e-stop the follower: zero within one period, latched through an enable
        fp.estop()
        drive_both(0.5)
        fp.enable(True)
        drive_both(0.5)
        after = [c for c in fp.commands if c[0] > sent]
        first_zero = next(c for c in after if c[1] == 0.0)
        assert first_zero[3] - sent <= 0.1 and all(c[1] == 0.0 for c in after if c[0] >= first_zero[0])
        assert fp.statuses[-1][1].startswith("e-stop"), fp.statuses
        response = fp.reset()  # the service, then enable: it drives again
        assert response is not None and response.success and "PD state cleared" in response.message
        fp.enable(True)
        lp.enable(True)
        n = len(fp.commands)
        drive_both(1.0)
        assert any(c[1] > 0.05 for c in fp.commands[n:]), fp.statuses
    finally:
        lp.close()
        fp.close()
        _stop(leader, follower)
    assert leader.returncode == 0 and follower.returncode == 0, log.read_text()  # SIGTERM: a clean stop
    topics: dict[str, int] = {}
    for m in read_ros2_messages(str(bag)):
        topics[m.channel.topic] = topics.get(m.channel.topic, 0) + 1
    assert {"/leader/scan", "/leader/odom", "/follower/pose", "/leader/enable", "/leader/cmd_vel", "/leader/leader_pose",
            "/leader/status"} <= set(topics), topics
    assert topics["/leader/cmd_vel"] >= 30


def test_a_node_killed_and_restarted_picks_up_again(exported, tmp_path):
    dom, log = domain(), tmp_path / "leader.log"
    params = {"policy_dir": exported, "start_enabled": True, "use_tf": False, "log": log}
    node = launch("leader", dom, "/leader", **params)
    probe = Probe(dom, "/leader")
    try:
        probe.drive(LEADER, FOLLOWER_BEHIND, 2.0)
        assert any(v > 0.05 for _, v, _, _ in probe.commands), (probe.statuses, log.read_text())
        node.kill()  # SIGKILL: no last zero, no clean-up
        node.wait(10)
        probe.drive(LEADER, FOLLOWER_BEHIND, 0.5)
        n = len(probe.commands)
        node = launch("leader", dom, "/leader", **params)
        end = time.monotonic() + 20
        while time.monotonic() < end and not any(c[1] > 0.05 for c in probe.commands[n:]):
            probe.drive(LEADER, FOLLOWER_BEHIND, 0.2)
        assert any(c[1] > 0.05 for c in probe.commands[n:]), log.read_text()
    finally:
        probe.close()
        _stop(node)


def test_pip_only_install_runs_the_leader_on_the_wire(exported, tmp_path):
    """`pip install ./runtime "./runtime/ros2[dds]"` into a fresh venv (no ROS 2, no JAX): the leader node
    started with `python -m lfjax_ros2.leader --ros-args ...` drives a probe in another process."""
    import shutil

    ignore = shutil.ignore_patterns("__pycache__", "build", "*.egg-info")
    runtime = shutil.copytree(ROOT / "runtime", tmp_path / "runtime", ignore=ignore)
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=120)
    py = venv / "bin" / "python"
    pip = subprocess.run([str(py), "-m", "pip", "install", "-q", "-c", str(ROOT / "constraints.txt"), str(runtime),
                          f"{runtime / 'ros2'}[dds]"], capture_output=True, text=True, timeout=300)
    assert pip.returncode == 0, pip.stderr[-2000:]
    dom = domain()
    script = (f"import importlib.util, math\n"
              f"assert importlib.util.find_spec('jax') is None and importlib.util.find_spec('rclpy') is None\n"
              f"from lfjax_ros2.probe import Probe, launch\n"
              f"node = launch('leader', {dom}, '/leader', policy_dir={str(exported)!r}, start_enabled=True, use_tf=False)\n"
              f"with Probe({dom}, '/leader') as p:\n"
              f"    p.drive({LEADER}, {FOLLOWER_BEHIND}, 2.5)\n"
              f"node.terminate(); node.wait(10)\n"
              f"print(sum(c[1] > 0.05 for c in p.commands), p.statuses[-1][1])\n")
    r = subprocess.run([str(py), "-c", script], capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr[-2000:]
    driving, status = r.stdout.split(maxsplit=1)
    assert int(driving) >= 10 and status.strip() == "driving", r.stdout
