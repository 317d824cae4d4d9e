"""One simulated episode as a ROS 2 bag (MCAP, ROS 2's CDR encoding): what a robot's recorder would hold, for
Foxglove, PlotJuggler, `ros2 bag play` and rosbags; and such a bag read back into arrays.

Topics (frame `map` is the world; robot k's base frame is `<robot>/base_link`; robots are `leader`, `follower`,
`follower2`, …, as the launch file names them):

| topic | type | what |
|---|---|---|
| `/world/markers` | visualization_msgs/MarkerArray | the walls (LINE_LIST) and the goal (CYLINDER), once at t = 0 |
| `/tf` | tf2_msgs/TFMessage | map → every robot's base_link, every step |
| `/<robot>/odom` | nav_msgs/Odometry | pose, and the twist that moved it to the next state (body frame) |
| `/leader/scan` | sensor_msgs/LaserScan | the 21 beams over ±60° the policy saw (world.md §4) |
| `/leader/cmd_vel` | geometry_msgs/TwistStamped | the chosen action's (v, ω) from the action table |
| `/leader/action` | std_msgs/Int32 | the chosen action's index |
| `/episode/outcome` | std_msgs/String | the outcome, at the last step |

Times are simulated: step t is at t · dt from 0.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from lfjax.env import geometry as geo
from lfjax.env.actions import action_table
from lfjax.env.config import EnvConfig
from lfjax.env.params import EnvParams
from lfjax.resources import runtime_importable
from lfjax.viz.trajectory import Trajectory

WORLD_FRAME = "map"


def robot_names(num_followers: int) -> list[str]:
    """The robots' namespaces: leader, follower, follower2, …"""
    return ["leader", "follower"] + [f"follower{k}" for k in range(2, num_followers + 1)]


def _time(seconds: float) -> dict[str, int]:
    ns = int(round(seconds * 1e9))
    return {"sec": ns // 10**9, "nanosec": ns % 10**9}


def _header(seconds: float, frame: str) -> dict[str, Any]:
    return {"stamp": _time(seconds), "frame_id": frame}


def _pose(p: np.ndarray) -> dict[str, Any]:
    half = 0.5 * float(p[2])
    return {"position": {"x": float(p[0]), "y": float(p[1]), "z": 0.0},
            "orientation": {"x": 0.0, "y": 0.0, "z": math.sin(half), "w": math.cos(half)}}


def _twist(v: float, omega: float) -> dict[str, Any]:
    return {"linear": {"x": float(v), "y": 0.0, "z": 0.0}, "angular": {"x": 0.0, "y": 0.0, "z": float(omega)}}


def body_twists(poses: np.ndarray, dt: float) -> np.ndarray:
    """Poses [T+1, 3] → the (v, ω) that moved each to the next, in its body frame [T+1, 2] (the last: 0)."""
    d = np.diff(poses, axis=0)
    heading = poses[:-1, 2]
    v = (np.cos(heading) * d[:, 0] + np.sin(heading) * d[:, 1]) / dt
    omega = np.remainder(d[:, 2] + np.pi, 2 * np.pi) - np.pi
    return np.concatenate([np.stack([v, omega / dt], -1), np.zeros((1, 2))])


def markers(params: EnvParams, goal_radius: float) -> dict[str, Any]:
    """The walls and the goal as a visualization_msgs/MarkerArray."""
    segments = np.asarray(geo.wall_segments(params), np.float64).reshape(-1, 2, 2)
    goal = np.asarray(geo.goal_position(params), np.float64)
    base = {"header": _header(0.0, WORLD_FRAME), "ns": "world", "action": 0, "frame_locked": False}
    walls = {**base, "id": 0, "type": 5, "pose": _pose(np.zeros(3)), "scale": {"x": 0.08, "y": 0.0, "z": 0.0},
             "color": {"r": 0.2, "g": 0.2, "b": 0.2, "a": 1.0},
             "points": [{"x": float(x), "y": float(y), "z": 0.0} for seg in segments for x, y in seg]}
    target = {**base, "id": 1, "type": 3, "pose": _pose(np.array([goal[0], goal[1], 0.0])),
              "scale": {"x": 2 * goal_radius, "y": 2 * goal_radius, "z": 0.05},
              "color": {"r": 0.1, "g": 0.7, "b": 0.2, "a": 0.6}}
    return {"markers": [walls, target]}


def write_episode(traj: Trajectory, params: EnvParams, config: EnvConfig, path: str | Path,
                  provenance: dict[str, str] | None = None) -> dict[str, int]:
    """Write one episode as an MCAP ROS 2 bag (`provenance`, e.g. command, git commit, CPU, as its `lfjax`
    metadata record) → messages per topic."""
    runtime_importable()
    from lfjax_runtime.bag import BagWriter

    names = robot_names(traj.followers.shape[1])
    poses = [traj.leader] + [traj.followers[:, k] for k in range(traj.followers.shape[1])]  # [T+1, 3] each
    twists = [body_twists(p, traj.dt) for p in poses]
    table = np.asarray(action_table(config.action_table), np.float64)  # [A, 2] (v, ω)
    fov, n = float(config.fov), traj.ranges.shape[1]
    with BagWriter(path) as bag:
        if provenance:
            bag.metadata("lfjax", provenance)
        bag.write("/world/markers", "visualization_msgs/msg/MarkerArray", markers(params, config.goal_radius), 0)
        for t in range(traj.steps + 1):
            sec = t * traj.dt
            ns = int(round(sec * 1e9))
            tf = []
            for name, pose, twist in zip(names, poses, twists):
                child = f"{name}/base_link"
                p = _pose(pose[t])
                tf.append({"header": _header(sec, WORLD_FRAME), "child_frame_id": child,
                           "transform": {"translation": p["position"], "rotation": p["orientation"]}})
                bag.write(f"/{name}/odom", "nav_msgs/msg/Odometry",
                          {"header": _header(sec, WORLD_FRAME), "child_frame_id": child, "pose": {"pose": p},
                           "twist": {"twist": _twist(*twist[t])}}, ns)
            bag.write("/tf", "tf2_msgs/msg/TFMessage", {"transforms": tf}, ns)
            bag.write("/leader/scan", "sensor_msgs/msg/LaserScan",
                      {"header": _header(sec, "leader/base_link"), "angle_min": -fov / 2, "angle_max": fov / 2,
                       "angle_increment": fov / (n - 1) if n > 1 else 0.0, "scan_time": traj.dt, "range_min": 0.0,
                       "range_max": float(config.max_range), "ranges": [float(r) for r in traj.ranges[t]]}, ns)
            if t < traj.steps:
                a = int(traj.actions[t])
                bag.write("/leader/cmd_vel", "geometry_msgs/msg/TwistStamped",
                          {"header": _header(sec, "leader/base_link"), "twist": _twist(*table[a])}, ns)
                bag.write("/leader/action", "std_msgs/msg/Int32", {"data": a}, ns)
        bag.write("/episode/outcome", "std_msgs/msg/String", {"data": traj.outcome},
                  int(round(traj.steps * traj.dt * 1e9)))
        return dict(bag.counts)


def _yaw(q: Any) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def read_episode(path: str | Path) -> dict[str, Any]:
    """A bag `write_episode` wrote (or one with the same topics), read with mcap's ROS 2 reader → `times` [T+1],
    `poses` {robot: [T+1, 3]}, `ranges` [T+1, n], `scan_angles` [n], `cmd` [T, 2], `walls` [S, 2, 2], `goal` [2],
    `outcome`."""
    from mcap_ros2.reader import read_ros2_messages

    poses: dict[str, list] = {}
    times, ranges, cmd, walls, goal, angles, outcome = [], [], [], None, None, None, ""
    for m in read_ros2_messages(str(path)):
        topic, msg = m.channel.topic, m.ros_msg
        if topic.endswith("/odom"):
            p = msg.pose.pose
            poses.setdefault(topic.split("/")[1], []).append((p.position.x, p.position.y, _yaw(p.orientation)))
        elif topic == "/leader/scan":
            times.append(m.log_time_ns * 1e-9)
            ranges.append(list(msg.ranges))
            angles = msg.angle_min + msg.angle_increment * np.arange(len(msg.ranges))
        elif topic == "/leader/cmd_vel":
            cmd.append((msg.twist.linear.x, msg.twist.angular.z))
        elif topic == "/world/markers":
            for marker in msg.markers:
                if marker.type == 5:  # LINE_LIST: the walls
                    walls = np.array([(q.x, q.y) for q in marker.points]).reshape(-1, 2, 2)
                elif marker.type == 3:  # CYLINDER: the goal
                    goal = np.array([marker.pose.position.x, marker.pose.position.y])
        elif topic == "/episode/outcome":
            outcome = msg.data
    return {"times": np.array(times), "poses": {k: np.array(v) for k, v in poses.items()},
            "ranges": np.array(ranges, np.float32), "scan_angles": np.asarray(angles), "cmd": np.array(cmd),
            "walls": walls, "goal": goal, "outcome": outcome}
