"""`MujocoWorld`: one mission's MuJoCo model and data, with the robots' command path (an actuation-lag buffer in
front of the velocity servos), their poses, the LiDAR and the contacts by kind.

    world = MujocoWorld(params, num_followers=1, robot="pioneer")
    world.set_poses(poses)                      # [N + 1, 3], the leader first
    world.command(commands)                     # [N + 1, 2] (v, ω): reach the servos `lag` seconds later
    kinds = world.advance(50)                   # 50 physics steps of 2 ms; the contact kinds seen on the way
"""

from __future__ import annotations

import collections

import mujoco
import numpy as np

from lfjax.env import geometry as geo
from lfjax.env.params import EnvParams
from lfjax.sim import lidar
from lfjax.sim.model import TIMESTEP, RobotClass, build_mjcf

CONTACT_KINDS = ("leader_wall", "follower_wall", "robot_robot")
SUBSTEPS = 50  # physics steps per 0.1 s control step


def wrap_angle(a: np.ndarray | float) -> np.ndarray:
    """Angle wrapped to [−π, π)."""
    return (np.asarray(a, np.float64) + np.pi) % (2 * np.pi) - np.pi


class MujocoWorld:
    """The physics of one mission: N + 1 robots (row 0 the leader) of one robot class among the walls of one
    `EnvParams` geometry."""

    def __init__(self, params: EnvParams, num_followers: int = 1, robot: RobotClass | str = "ideal"):
        self.params = params
        self.robot = RobotClass.preset(robot) if isinstance(robot, str) else robot
        self.num_robots = num_followers + 1
        self.model = mujoco.MjModel.from_xml_string(build_mjcf(params, num_followers, self.robot))
        self.data = mujoco.MjData(self.model)
        self.segments = np.asarray(geo.wall_segments(params), np.float64)  # [7, 4]
        name = lambda kind, n: mujoco.mj_name2id(self.model, kind, n)  # noqa: E731
        self.bodies = [name(mujoco.mjtObj.mjOBJ_BODY, f"robot{i}") for i in range(self.num_robots)]
        robot_geoms = [name(mujoco.mjtObj.mjOBJ_GEOM, f"robot{i}_body") for i in range(self.num_robots)]
        # geom id → robot index, or -1 for a wall (−2: anything else)
        self._owner = np.full(self.model.ngeom, -2, np.int64)
        for g in range(self.model.ngeom):
            if (mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_GEOM, g) or "").startswith("wall_"):
                self._owner[g] = -1
        self._owner[robot_geoms] = np.arange(self.num_robots)
        self._qadr = np.array([self.model.jnt_qposadr[name(mujoco.mjtObj.mjOBJ_JOINT, f"robot{i}_{j}")]
                               for i in range(self.num_robots) for j in ("x", "y", "yaw")]).reshape(-1, 3)
        self._dadr = self.model.jnt_dofadr[[name(mujoco.mjtObj.mjOBJ_JOINT, f"robot{i}_{j}")
                                            for i in range(self.num_robots) for j in ("x", "y", "yaw")]].reshape(-1, 3)
        self._lag_steps = int(round(self.robot.lag / TIMESTEP))
        self.reset_commands()

    def reset_commands(self) -> None:
        """Empty the lag buffer and zero every servo's set point (the robots stand still)."""
        self._pending: collections.deque[tuple[int, np.ndarray]] = collections.deque()
        self.substep = 0
        self.data.ctrl[:] = 0.0

    def set_poses(self, poses: np.ndarray) -> None:
        """Place the robots at rest at poses [N + 1, 3] (x, y, θ)."""
        poses = np.asarray(poses, np.float64).reshape(self.num_robots, 3)
        self.data.qpos[self._qadr.reshape(-1)] = poses.reshape(-1)
        self.data.qvel[:] = 0.0
        self.reset_commands()
        mujoco.mj_forward(self.model, self.data)

    def poses(self) -> np.ndarray:
        """The robots' poses (x, y, θ wrapped) → [N + 1, 3]."""
        q = self.data.qpos[self._qadr].copy()  # [N + 1, 3]
        q[:, 2] = wrap_angle(q[:, 2])
        return q

    def velocities(self) -> np.ndarray:
        """Each robot's (forward speed m/s, yaw rate rad/s) in its body frame → [N + 1, 2]."""
        qd = self.data.qvel[self._dadr]  # [N + 1, 3] world-frame (ẋ, ẏ, θ̇)
        th = self.data.qpos[self._qadr[:, 2]]
        return np.stack([np.cos(th) * qd[:, 0] + np.sin(th) * qd[:, 1], qd[:, 2]], -1)

    def command(self, commands: np.ndarray) -> None:
        """Send (v, ω) [N + 1, 2] now; it reaches the servos after the robot class's lag (2 ms resolution)."""
        self._pending.append((self.substep + self._lag_steps, np.asarray(commands, np.float64).reshape(-1, 2)))

    def _apply_due(self) -> None:
        """Move every command whose time has come onto the servos (forward, lateral = 0, yaw per robot)."""
        while self._pending and self._pending[0][0] <= self.substep:
            _, cmd = self._pending.popleft()
            ctrl = np.zeros((self.num_robots, 3))
            ctrl[:, 0], ctrl[:, 2] = cmd[:, 0], cmd[:, 1]
            self.data.ctrl[:] = ctrl.reshape(-1)

    def advance(self, substeps: int = SUBSTEPS) -> set[str]:
        """Run `substeps` physics steps → the contact kinds (`CONTACT_KINDS`) touching on any of them."""
        kinds: set[str] = set()
        for _ in range(substeps):
            self._apply_due()
            mujoco.mj_step(self.model, self.data)
            self.substep += 1
            if self.data.ncon:
                kinds |= self.contact_kinds()
        return kinds

    def contact_kinds(self) -> set[str]:
        """The kinds of the contacts in the current data that touch or penetrate (distance ≤ 0)."""
        n = self.data.ncon
        geoms = self.data.contact.geom[:n]  # [n, 2]
        touching = self.data.contact.dist[:n] <= 0.0  # [n]
        kinds = set()
        for g1, g2 in geoms[touching]:
            a, b = sorted((int(self._owner[g1]), int(self._owner[g2])))
            if a == -1 and b >= 0:
                kinds.add("leader_wall" if b == 0 else "follower_wall")
            elif a >= 0:
                kinds.add("robot_robot")
        return kinds

    def scan(self, robot: int = 0, layout: str = "full", see_robots: bool = True) -> np.ndarray:
        """Noiseless ranges of robot `robot`'s LiDAR in a layout of `lidar.LAYOUTS` → [K] m."""
        angles, _, _ = lidar.layout_angles(layout)
        return lidar.cast(self.model, self.data, self.poses()[robot], angles, self.bodies[robot],
                          lidar.geom_groups(see_robots))
