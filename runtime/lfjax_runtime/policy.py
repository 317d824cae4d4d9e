"""`LeaderPolicy`: an exported lfjax policy that acts from robot data, with numpy (or onnxruntime) only.

    policy = LeaderPolicy.load("results/exported/pqn_seed0")
    policy.reset()                                                   # at the start of each run
    v, omega = policy.act(scan, leader_pose, follower_rel, mission)   # once per control step (10 Hz)

An exported folder holds `policy.json` (network shape, action table, frame stack, observation scales, source)
and `weights.npz` (and optionally an `.onnx` graph of the same network); `scripts/export_policy.py` in the
lfjax repository writes it.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from lfjax_runtime.network import check_weights, q_values
from lfjax_runtime.observation import (
    Mission,
    ObservationConfig,
    clearance,
    current_target,
    follower_world_position,
    observe_frame,
    push_frame,
    resample_scan,
    update_passed,
)

POLICY_JSON = "policy.json"
WEIGHTS_FILE = "weights.npz"
FORMAT = "lfjax-runtime/1"


@dataclasses.dataclass
class LaserScan:
    """The fields of a ROS `sensor_msgs/LaserScan` the policy reads (any object with them works as well)."""

    ranges: Any  # [N] metres
    angle_min: float  # rad, angle of ranges[0] from the sensor's x axis (ahead), counter-clockwise positive
    angle_increment: float  # rad between consecutive rays
    range_max: float  # m, readings beyond it mean no return


def load_weights(path: str | Path) -> dict[str, np.ndarray]:
    """The arrays of a `weights.npz` → name → float32 array."""
    with np.load(Path(path), allow_pickle=False) as z:
        return {k: np.asarray(z[k], np.float32) for k in z.files}


class LeaderPolicy:
    """The greedy leader policy of an exported folder, plus the state that turns robot data into its input:
    the frame stack, the milestone latches and the previous command."""

    def __init__(self, meta: dict, weights: dict[str, np.ndarray], onnx_path: Path | None = None):
        if meta.get("format") != FORMAT:
            raise ValueError(f"policy.json format must be {FORMAT!r}, got {meta.get('format')!r}")
        self.meta = meta
        self.network = dict(meta["network"])
        check_weights(weights, self.network)
        self.weights = weights
        self.frame_stack = int(meta["frame_stack"])
        self.obs_config = ObservationConfig.from_dict(meta["observation"])
        self.actions = np.asarray(meta["actions"]["values"], np.float64).reshape(-1, 2)  # [A, 2] (v, ω)
        if self.actions.shape[0] != int(self.network["num_actions"]):
            raise ValueError(f"the action table has {self.actions.shape[0]} rows, the network "
                             f"{self.network['num_actions']} outputs")
        if self.frame_stack * self.obs_config.frame_dim != int(self.network["input_dim"]):
            raise ValueError(f"frame_stack × frame_dim = {self.frame_stack * self.obs_config.frame_dim} differs "
                             f"from the network's input_dim {self.network['input_dim']}")
        self._session = None
        if onnx_path is not None:
            self._session = _onnx_session(onnx_path)
        self.reset()

    @classmethod
    def load(cls, path: str | Path, backend: str = "numpy") -> LeaderPolicy:
        """Load an exported folder. `backend="onnx"` evaluates the network with onnxruntime on the folder's
        `.onnx` file (the `onnx` extra); the observation logic is the same."""
        path = Path(path)
        if not (path / POLICY_JSON).is_file():
            raise ValueError(f"no {POLICY_JSON} in {str(path)!r} (an exported policy folder)")
        meta = json.loads((path / POLICY_JSON).read_text())
        weights = load_weights(path / meta.get("weights_file", WEIGHTS_FILE))
        if backend not in ("numpy", "onnx"):
            raise ValueError(f"backend must be 'numpy' or 'onnx', got {backend!r}")
        onnx_path = None
        if backend == "onnx":
            name = (meta.get("onnx") or {}).get("file")
            if not name or not (path / name).is_file():
                raise ValueError(f"{str(path)!r} holds no .onnx file named in policy.json (export with --onnx)")
            onnx_path = path / name
        return cls(meta, weights, onnx_path)

    @property
    def obs_dim(self) -> int:
        return int(self.network["input_dim"])

    def q_values(self, stacked_obs: np.ndarray) -> np.ndarray:
        """[B, 36·frame_stack] float32 (newest frame first, as lfjax's FrameStack) → Q [B, num_actions]."""
        if self._session is None:
            return q_values(self.weights, self.network, stacked_obs)
        x = np.asarray(stacked_obs, np.float32)
        single = x.ndim == 1
        q = self._session.run(["q_values"], {"obs": x[None] if single else x})[0]
        return q[0] if single else q

    def greedy_action(self, stacked_obs: np.ndarray) -> np.ndarray:
        """[B, obs_dim] → [B] int greedy action indices (ties: the lowest index, as jnp.argmax)."""
        return np.argmax(self.q_values(stacked_obs), axis=-1)

    def reset(self) -> None:
        """Forget the episode: empty frame stack, milestones not passed, previous command (0, 0)."""
        self.frames: np.ndarray | None = None  # [frame_stack, frame_dim], newest first
        self.passed: np.ndarray | None = None  # [K - 1] milestone latches
        self.prev_command = (0.0, 0.0)
        self.last_frame: np.ndarray | None = None
        self.last_action: int | None = None
        self.last_q: np.ndarray | None = None

    def observe(self, scan: Any, leader_pose: Any, follower_rel: Any, mission: Mission,
                follower_clearance: float | None = None, velocity: Any = None) -> np.ndarray:
        """Advance the milestone latches and the frame stack with this step's data → the stacked observation
        [frame_stack · frame_dim] float32 (what `act` feeds the network). Arguments as for `act`. Raises
        `ValueError` for inputs it cannot use, a frame that is not finite among them."""
        cfg = self.obs_config
        pose = np.asarray(leader_pose, np.float64).reshape(-1)[:3]
        rel = np.asarray(follower_rel, np.float64).reshape(-1)[:2]
        if pose.shape != (3,) or rel.shape != (2,) or not (np.all(np.isfinite(pose)) and np.all(np.isfinite(rel))):
            raise ValueError("leader_pose must be finite (x, y, θ) and follower_rel finite (x, y[, θ])")
        beams = resample_scan(scan.ranges, float(scan.angle_min), float(scan.angle_increment), float(scan.range_max),
                              cfg.num_beams, cfg.fov, cfg.max_range)  # [num_beams]
        passed = np.zeros(len(mission.waypoints) - 1, bool) if self.passed is None else self.passed
        if passed.shape[0] != len(mission.waypoints) - 1:
            raise ValueError("the mission changed its number of waypoints mid-episode: call reset() first")
        self.passed = update_passed(passed, pose[:2], mission)
        target, flags = current_target(self.passed, mission, cfg.target_mode)
        if follower_clearance is None:
            if mission.walls is None:
                raise ValueError("the mission has no walls: pass follower_clearance (metres) to act()")
            follower_clearance = clearance(follower_world_position(pose, rel), mission.walls)
        if velocity is not None:
            velocity = np.asarray(velocity, np.float64).reshape(-1)[:2]
            if velocity.shape != (2,) or not np.all(np.isfinite(velocity)):
                raise ValueError("velocity must be finite (v, ω)")
        frame = observe_frame(cfg, pose, rel, target, flags, beams, self.prev_command, float(follower_clearance),
                              velocity)
        if not np.all(np.isfinite(frame)):  # e.g. poses so far out that distances overflow: the Q-values would be NaN
            raise ValueError("the observation is not finite (a pose or distance too large?)")
        self.frames = push_frame(self.frames, frame, self.frame_stack)
        self.last_frame = frame
        return self.frames.reshape(-1)

    def act(self, scan: Any, leader_pose: Any, follower_rel: Any, mission: Mission,
            follower_clearance: float | None = None, velocity: Any = None) -> tuple[float, float]:
        """One control step → the command (v m/s, ω rad/s) to hold for the next dt (0.1 s).

        scan: a `LaserScan` or any object with `ranges`, `angle_min`, `angle_increment`, `range_max` (a ROS
        `sensor_msgs/LaserScan` as it is), mounted at the leader's centre facing ahead, any beam count and
        field of view covering ±60°; leader_pose: (x, y, θ) in the mission's world frame (odometry);
        follower_rel: the follower's (x ahead, y left[, θ]) in the leader frame, as received; mission: a
        `Mission`; follower_clearance: the follower's distance to the nearest wall in metres, computed from
        `mission.walls` when not given; velocity: the leader's measured (v m/s, ω rad/s) from odometry, needed
        by a policy whose `obs_config.velocity` is set (trained with velocity_obs) and ignored otherwise."""
        obs = self.observe(scan, leader_pose, follower_rel, mission, follower_clearance, velocity)
        q = self.q_values(obs[None])[0]  # [A]
        a = int(np.argmax(q))
        self.last_q, self.last_action = q, a
        self.prev_command = (float(self.actions[a, 0]), float(self.actions[a, 1]))
        return self.prev_command

    def arrived(self, leader_pose: Any, mission: Mission) -> bool:
        """Whether the leader is within the mission's goal radius of the goal (where lfjax's episode succeeds)."""
        p = np.asarray(leader_pose, np.float64).reshape(-1)
        return math.hypot(p[0] - mission.goal[0], p[1] - mission.goal[1]) < mission.goal_radius


def _onnx_session(path: Path) -> Any:
    try:
        import onnxruntime as ort
    except ImportError as err:
        raise ImportError("backend='onnx' needs onnxruntime: pip install 'lfjax-runtime[onnx]'") from err
    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 1
    return ort.InferenceSession(str(path), opts, providers=["CPUExecutionProvider"])
