"""A ray-cast LiDAR in the MuJoCo world (`mujoco.mj_multiRay`), at a robot's centre in the plane of its
mid-height, its own body excluded from the rays.

Two layouts:

- `full`: 360 rays, a full circle from −π in steps of 2π/360 (what a robot's LiDAR gives); the runtime
  resamples it to the trained beams (its nearest-ray rule picks the rays at exactly −60°, −54°, …, +60°);
- `beams`: exactly the JAX world's beams, 21 over ±60° (world.md §4), for the reproduction check.

Readings are the distance to the first geom hit, `range_max` (3.0 m) where nothing is hit within range, then
Gaussian noise σ, then clipped to [0, range_max], as lfjax's fault model noises a scan (world.md §16).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from lfjax.sim.model import ROBOT_GROUP, SCAN_HEIGHT, WALL_GROUP

RANGE_MAX = 3.0  # m, the trained range
RANGE_MIN = 0.05  # m, the scan's range_min: below it a reading is invalid (a dropped ray reading 0, REP 117)
FULL_RAYS = 360
JAX_BEAMS, JAX_FOV = 21, 2 * math.pi / 3
LAYOUTS = ("full", "beams")


def layout_angles(layout: str) -> tuple[np.ndarray, float, float]:
    """(ray angles relative to the heading [K], angle_min, angle_increment) of a scan layout."""
    if layout == "full":
        inc = 2 * math.pi / FULL_RAYS
        return -math.pi + inc * np.arange(FULL_RAYS), -math.pi, inc
    if layout == "beams":
        inc = JAX_FOV / (JAX_BEAMS - 1)
        return np.linspace(-JAX_FOV / 2, JAX_FOV / 2, JAX_BEAMS), -JAX_FOV / 2, inc
    raise ValueError(f"lidar layout must be one of {list(LAYOUTS)}, got {layout!r}")


def geom_groups(see_robots: bool) -> np.ndarray:
    """The geom-group mask of the rays → [6] uint8: the walls, and the other robots if `see_robots`."""
    mask = np.zeros(6, np.uint8)
    mask[WALL_GROUP] = 1
    if see_robots:
        mask[ROBOT_GROUP] = 1
    return mask


def cast(model: mujoco.MjModel, data: mujoco.MjData, pose: np.ndarray, angles: np.ndarray, body: int,
         groups: np.ndarray, range_max: float = RANGE_MAX) -> np.ndarray:
    """Exact ranges along each ray from pose (x, y, θ) [3] at angles [K] off its heading, `body` excluded
    → [K] in [0, range_max] (range_max where nothing is hit within range)."""
    world = pose[2] + angles  # [K]
    vec = np.stack([np.cos(world), np.sin(world), np.zeros_like(world)], -1).reshape(-1)  # [3K]
    pnt = np.array([pose[0], pose[1], SCAN_HEIGHT])
    n = angles.shape[0]
    geomid = np.zeros(n, np.int32)
    dist = np.zeros(n, np.float64)
    mujoco.mj_multiRay(model, data, pnt, vec, groups, 1, body, geomid, dist, None, n, range_max)
    return np.where(geomid < 0, range_max, np.clip(dist, 0.0, range_max))  # [K]


def dropped(ranges: np.ndarray, p: float, rng: np.random.Generator | None) -> np.ndarray:
    """Each reading of ranges [K] dropped with probability p → [K]: half the drops read 0, half +inf (the two
    ways drivers report a missing return; the runtime reads both as no return). p = 0: unchanged."""
    if p <= 0:
        return ranges
    if rng is None:
        raise ValueError("beam dropout needs a numpy Generator")
    drop, zero = rng.random(ranges.shape) < p, rng.random(ranges.shape) < 0.5
    return np.where(drop, np.where(zero, 0.0, np.inf), ranges)


def noisy(ranges: np.ndarray, sigma: float, rng: np.random.Generator | None, range_max: float = RANGE_MAX
          ) -> np.ndarray:
    """ranges [K] + N(0, σ²) per reading, clipped to [0, range_max] → [K] (σ = 0: unchanged)."""
    if sigma <= 0:
        return ranges
    if rng is None:
        raise ValueError("LiDAR noise needs a numpy Generator")
    return np.clip(ranges + rng.normal(0.0, sigma, ranges.shape), 0.0, range_max)
