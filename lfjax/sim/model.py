"""The MJCF of one mission: the walls of an `EnvParams` geometry as thin boxes, the milestones as sites, and
N + 1 planar robots (the leader, then the followers) with velocity servos built from a robot class of
`lfjax.env.dynamics.PRESETS`.

Each robot is a 12 kg disc of radius 0.25 m (a cylinder, inertia ½·m·r² about z) on three joints, slide-x,
slide-y and hinge-z, so qpos is exactly its pose (x, y, θ). It is driven by three velocity servos acting in the
body frame through a site transmission:

- forward: kv = m / tau, force limit m · accel (a first-order velocity loop with an acceleration limit);
- lateral: held at 0 with a deadbeat gain and a high force, i.e. no side slip;
- yaw: kv = I / tau, torque limit I · alpha.

This is a differential-drive base without wheels on purpose: wheel–floor contacts would need friction and
contact tuning, and the sim would then measure MuJoCo's friction model rather than the policy. There is no
floor and no gravity (the robots have no z freedom), so the only contacts are robot–wall and robot–robot.

The integrator is MuJoCo's semi-implicit Euler at a 2 ms timestep, in which a velocity servo is explicit:
per step v ← v + clip((u − v)·h/tau, ±accel·h), the update `lfjax.env.dynamics.advance` makes per substep
(there with h = dt / substeps). With tau below the timestep (the `ideal` class has tau = 0) the gain is the
deadbeat m / h, which closes the whole error in one step, as the JAX update does then (explicit Euler would stay
stable up to twice that gain).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from lfjax.env import geometry as geo
from lfjax.env.dynamics import PRESETS
from lfjax.env.params import EnvParams

TIMESTEP = 0.002  # s, the physics step (50 per 0.1 s control step)
ROBOT_MASS = 12.0  # kg
ROBOT_RADIUS = 0.25  # m, world.md §3's body_radius
ROBOT_HALF_HEIGHT = 0.1  # m
SCAN_HEIGHT = ROBOT_HALF_HEIGHT  # m, the LiDAR plane: the robots' mid-height
WALL_HALF_HEIGHT = 0.2  # m
INNER_HALF_THICKNESS = 1e-4  # m, walls seen from both sides are centred on their segment, 0.2 mm thick (the
# JAX world's walls are lines: a thicker box moves the gap's and door's edges for rays that graze them)
OUTER_THICKNESS = 0.05  # m, walls seen only from inside lie outside the room, their inner face on the segment
LATERAL_FORCE = 1.0e5  # N, the no-side-slip servo's limit (far above any force the other servos exert)
WALL_GROUP, ROBOT_GROUP, VISUAL_GROUP = 0, 1, 2  # geom groups: rays see 0 (and 1), never 2 (drawing only)
VISUAL_HALF_THICKNESS = 0.04  # m, how thick the thin walls are drawn


@dataclasses.dataclass(frozen=True)
class RobotClass:
    """A robot class in physical units: linear/angular acceleration limits (m/s², rad/s²), the actuation lag (s)
    and the velocity-loop time constant (s, 0: the limit alone)."""

    accel: float
    alpha: float
    lag: float
    tau: float

    @classmethod
    def preset(cls, name: str) -> RobotClass:
        """One of `lfjax.env.dynamics.PRESETS` (ideal, pioneer, sluggish)."""
        if name not in PRESETS:
            raise ValueError(f"dynamics must be one of {sorted(PRESETS)}, got {name!r}")
        return cls(**{k: float(v) for k, v in PRESETS[name].items()})


def yaw_inertia(mass: float = ROBOT_MASS, radius: float = ROBOT_RADIUS) -> float:
    """I_zz of a solid cylinder, kg·m²: ½·m·r²."""
    return 0.5 * mass * radius * radius


def servo_gains(robot: RobotClass, mass: float = ROBOT_MASS, radius: float = ROBOT_RADIUS
                ) -> dict[str, tuple[float, float]]:
    """(kv, force limit) of the three servos: forward (N·s/m, N), lateral, yaw (N·m·s/rad, N·m)."""
    inertia = yaw_inertia(mass, radius)
    tau = max(robot.tau, TIMESTEP)  # below one step: deadbeat, the stable limit of explicit Euler
    return {"forward": (mass / tau, mass * robot.accel),
            "lateral": (mass / TIMESTEP, LATERAL_FORCE),
            "yaw": (inertia / tau, inertia * robot.alpha)}


def _segments(params: EnvParams) -> np.ndarray:
    """The 7 wall segments of `params` in float64 → [7, 4] (rows as `geometry.wall_segments`)."""
    return np.asarray(geo.wall_segments(params), np.float64)


def wall_boxes(params: EnvParams) -> list[tuple[str, tuple[float, float], tuple[float, float]]]:
    """Each wall as (name, box centre (x, y), half sizes (along x, along y)) → 7 entries.

    The bottom, left and top walls, seen only from inside, lie outside the 8 × 8 m box with their inner face on
    the segment, so a ray from inside reads the JAX world's range exactly (bottom and top run on by the
    thickness to close the corners). The walls seen from both sides, the inner wall and both parts of the right
    wall (the door's jambs), are boxes 0.2 mm thick centred on their segments."""
    seg = _segments(params)
    t, h = OUTER_THICKNESS, INNER_HALF_THICKNESS
    names = ("bottom", "left", "top", "right_low", "right_high", "inner_left", "inner_right")
    out = []
    for name, (x0, y0, x1, y1) in zip(names, seg):
        cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
        hx, hy = abs(x1 - x0) / 2, abs(y1 - y0) / 2
        if name in ("bottom", "top"):
            cy, hx, hy = cy + (t / 2 if name == "top" else -t / 2), hx + t, t / 2
        elif name == "left":
            cx, hx = cx - t / 2, t / 2
        elif name.startswith("right"):
            hx = h
        else:
            hy = h
        out.append((name, (cx, cy), (max(hx, 1e-5), max(hy, 1e-5))))
    return out


def _robot_xml(i: int, robot: RobotClass, rgba: str) -> tuple[str, str]:
    """(body XML, actuator XML) of robot i (0 = the leader)."""
    m, r, hh = ROBOT_MASS, ROBOT_RADIUS, ROBOT_HALF_HEIGHT
    izz = yaw_inertia()
    ixx = m * (3 * r * r + 4 * hh * hh) / 12
    body = f"""
    <body name="robot{i}" pos="0 0 {hh}">
      <joint name="robot{i}_x" type="slide" axis="1 0 0"/>
      <joint name="robot{i}_y" type="slide" axis="0 1 0"/>
      <joint name="robot{i}_yaw" type="hinge" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="{m}" diaginertia="{ixx} {ixx} {izz}"/>
      <geom name="robot{i}_body" type="cylinder" size="{r} {hh}" group="{ROBOT_GROUP}" rgba="{rgba}"
            contype="1" conaffinity="1" mass="0"/>
      <geom name="robot{i}_nose" type="box" pos="{r * 0.6} 0 {hh}" size="{r * 0.35} 0.03 0.01"
            contype="0" conaffinity="0" group="{VISUAL_GROUP}" rgba="0.1 0.1 0.1 1" mass="0"/>
      <site name="robot{i}_base" pos="0 0 0" size="0.01"/>
    </body>"""
    g = servo_gains(robot)
    acts = []
    for name, gear in (("forward", "1 0 0 0 0 0"), ("lateral", "0 1 0 0 0 0"), ("yaw", "0 0 0 0 0 1")):
        kv, limit = g[name]
        acts.append(f'<velocity name="robot{i}_{name}" site="robot{i}_base" gear="{gear}" kv="{kv:.10g}" '
                    f'forcelimited="true" forcerange="{-limit:.10g} {limit:.10g}"/>')
    return body, "\n    ".join(acts)


ROBOT_COLOURS = ("0.85 0.2 0.15 1", "0.15 0.35 0.85 1", "0.2 0.65 0.3 1", "0.6 0.3 0.7 1")


def build_mjcf(params: EnvParams, num_followers: int = 1, robot: RobotClass | str = "ideal") -> str:
    """The MJCF text of one mission: walls, milestone sites (gap, door, goal), a top-down camera and
    num_followers + 1 robots of one class (all at the origin: `MujocoWorld.set_poses` places them)."""
    robot = RobotClass.preset(robot) if isinstance(robot, str) else robot
    walls = "\n    ".join(
        f'<geom name="wall_{n}" type="box" pos="{cx:.10g} {cy:.10g} {WALL_HALF_HEIGHT}" '
        f'size="{hx:.10g} {hy:.10g} {WALL_HALF_HEIGHT}" group="{WALL_GROUP}" rgba="0.3 0.3 0.3 1" '
        f'contype="1" conaffinity="1"/>' for n, (cx, cy), (hx, hy) in wall_boxes(params))
    # the thin walls drawn 8 cm thick for the camera: visual only (no contacts, not in the rays' groups)
    shown = "\n    ".join(
        f'<geom name="shown_{n}" type="box" pos="{cx:.10g} {cy:.10g} {WALL_HALF_HEIGHT}" '
        f'size="{max(hx, VISUAL_HALF_THICKNESS):.10g} {max(hy, VISUAL_HALF_THICKNESS):.10g} {WALL_HALF_HEIGHT}" '
        f'group="{VISUAL_GROUP}" rgba="0.3 0.3 0.3 1" contype="0" conaffinity="0"/>'
        for n, (cx, cy), (hx, hy) in wall_boxes(params) if min(hx, hy) < VISUAL_HALF_THICKNESS)
    gap = np.asarray(geo.gap_centre(params), np.float64)
    door = np.asarray(geo.door_centre(params), np.float64)
    goal = np.asarray(geo.goal_position(params), np.float64)
    bodies, acts = zip(*(_robot_xml(i, robot, ROBOT_COLOURS[min(i, len(ROBOT_COLOURS) - 1)])
                         for i in range(num_followers + 1)))
    size = geo.WORLD_SIZE
    return f"""<mujoco model="lfjax_proving_ground">
  <option timestep="{TIMESTEP}" integrator="Euler" gravity="0 0 0"/>
  <visual><global offwidth="640" offheight="640"/><quality shadowsize="0"/></visual>
  <worldbody>
    <light pos="{size / 2} {size / 2} 10" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" pos="{size / 2 + 0.3} {size / 2} 0" size="5 5 0.1" rgba="0.93 0.93 0.9 1"
          contype="0" conaffinity="0" group="{VISUAL_GROUP}"/>
    <camera name="top" pos="{size / 2 + 0.3} {size / 2} 11.5" xyaxes="1 0 0 0 1 0" fovy="45"/>
    {walls}
    {shown}
    <site name="gap" pos="{gap[0]:.10g} {gap[1]:.10g} 0.01" size="0.05" rgba="0.9 0.7 0.1 1"/>
    <site name="door" pos="{door[0]:.10g} {door[1]:.10g} 0.01" size="0.05" rgba="0.9 0.7 0.1 1"/>
    <site name="goal" type="cylinder" pos="{goal[0]:.10g} {goal[1]:.10g} 0.005" size="0.3 0.005"
          rgba="0.2 0.8 0.3 0.5"/>
    {"".join(bodies)}
  </worldbody>
  <actuator>
    {chr(10).join(acts)}
  </actuator>
</mujoco>
"""

