"""A top-down video of one MuJoCo episode as a GIF: MuJoCo's own renderer (`mujoco.Renderer`, which needs an
OpenGL backend: set MUJOCO_GL=egl or osmesa before mujoco is imported), or, where no GL context can be made,
the same episode drawn with matplotlib from the physics state (walls, robots, LiDAR hits).

    recorder = Recorder()                        # an `episode.run_episode` hook
    run_episode(policy, params, cfg, hook=recorder)
    recorder.save("episode.gif")                 # → "mujoco" or "matplotlib": what drew it
"""

from __future__ import annotations

import io
from pathlib import Path

import mujoco
import numpy as np
from lfjax_runtime import LaserScan
from PIL import Image

from lfjax.sim import lidar
from lfjax.sim.model import ROBOT_RADIUS, SCAN_HEIGHT
from lfjax.sim.mujoco_world import MujocoWorld

FRAME_SIZE = 360  # px, square
HIT_MARK = 0.025  # m, radius of a drawn LiDAR hit


def _hits(world: MujocoWorld) -> np.ndarray:
    """World positions where the leader's full noiseless scan hits something within range → [H, 2]."""
    pose = world.poses()[0]
    angles, _, _ = lidar.layout_angles("full")
    ranges = world.scan(0, "full")  # [360]
    hit = ranges < lidar.RANGE_MAX
    ang = pose[2] + angles[hit]
    return pose[:2] + np.stack([np.cos(ang), np.sin(ang)], -1) * ranges[hit, None]


class Recorder:
    """Collects one frame every `every` control steps; draws with MuJoCo's renderer while it works."""

    def __init__(self, every: int = 2, backend: str | None = None):
        self.every = every
        self.frames: list[np.ndarray] = []
        self.states: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []  # (poses, hits, segments)
        self.renderer: mujoco.Renderer | None = None
        self.backend = backend  # None: try MuJoCo's renderer first; "matplotlib": never open GL

    def __call__(self, t: int, world: MujocoWorld, scan: LaserScan) -> None:
        """The `run_episode` hook: keep state s_t (every `every` steps; the scan drawn is the noiseless one)."""
        if t % self.every:
            return
        hits = _hits(world)
        self.states.append((world.poses(), hits, world.segments))
        if self.backend is None:
            self.backend = self._open(world)
        if self.backend == "mujoco":
            self.frames.append(self._render(world, hits))

    def _open(self, world: MujocoWorld) -> str:
        """Make the renderer → "mujoco", or "matplotlib" where no OpenGL context can be made."""
        try:
            self.renderer = mujoco.Renderer(world.model, FRAME_SIZE, FRAME_SIZE)
            return "mujoco"
        except Exception:  # noqa: BLE001 - any GL failure means the same: draw with matplotlib instead
            return "matplotlib"

    def _render(self, world: MujocoWorld, hits: np.ndarray) -> np.ndarray:
        """One MuJoCo frame from the top camera, the LiDAR hits added as small red spheres → [H, W, 3]."""
        r = self.renderer
        r.update_scene(world.data, camera="top")
        scene = r.scene
        for x, y in hits[: max(scene.maxgeom - scene.ngeom, 0)]:
            mujoco.mjv_initGeom(scene.geoms[scene.ngeom], mujoco.mjtGeom.mjGEOM_SPHERE, np.array([HIT_MARK, 0, 0]),
                                np.array([x, y, SCAN_HEIGHT]), np.eye(3).reshape(-1), np.array([1, 0.1, 0.1, 1], np.float32))
            scene.ngeom += 1
        return r.render().copy()

    def save(self, path: str | Path, fps: float = 5.0) -> str:
        """Write the GIF → the backend that drew it ("mujoco" or "matplotlib")."""
        frames = self.frames if self.backend == "mujoco" else [draw_state(*s) for s in self.states]
        images = [Image.fromarray(f).convert("P", palette=Image.ADAPTIVE, colors=64) for f in frames]
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        images[0].save(path, save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0,
                       optimize=True)
        return self.backend or "matplotlib"


def draw_state(poses: np.ndarray, hits: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """One top-down frame drawn with matplotlib: walls [S, 4], robots [R, 3] (the leader red), hits [H, 2]
    → [FRAME_SIZE, FRAME_SIZE, 3] uint8."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(FRAME_SIZE / 100, FRAME_SIZE / 100), dpi=100)
    for x0, y0, x1, y1 in segments:
        ax.plot([x0, x1], [y0, y1], color="0.25", lw=2)
    ax.scatter(hits[:, 0], hits[:, 1], s=2, color="tab:red")
    for i, (x, y, th) in enumerate(poses):
        colour = "tab:red" if i == 0 else "tab:blue"
        ax.add_patch(plt.Circle((x, y), ROBOT_RADIUS, color=colour, alpha=0.8))
        ax.plot([x, x + ROBOT_RADIUS * np.cos(th)], [y, y + ROBOT_RADIUS * np.sin(th)], color="k", lw=1)
    ax.set(xlim=(-0.3, 9.0), ylim=(-0.3, 8.3), aspect="equal", xticks=[], yticks=[])
    fig.tight_layout(pad=0.1)
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    buf.seek(0)
    return np.asarray(Image.open(buf).convert("RGB").resize((FRAME_SIZE, FRAME_SIZE)))
