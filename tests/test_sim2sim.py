"""The MuJoCo proving ground (`lfjax.sim`): it starts where the JAX world starts and takes its actions for the
first steps; a robot driven into a wall or another robot makes a contact of that kind; the servos follow the
robot class's numbers (acceleration limit, lag); the LiDAR reads the JAX world's ranges and not the robot's own
body; the training rules see a margin breach without a contact; the follower hears the leader 4 steps late;
the script writes its record; without OpenGL the video is drawn with matplotlib."""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mujoco")

import jax.numpy as jnp  # noqa: E402

from lfjax.env import geometry as geo  # noqa: E402
from lfjax.env.lidar import lidar_scan  # noqa: E402
from lfjax.sim import LeaderPolicy, MujocoWorld, run_episode  # noqa: E402
from lfjax.sim.draws import draw_geometries  # noqa: E402
from lfjax.sim.episode import Followers, breaches  # noqa: E402
from lfjax.sim.reproduce import REPRODUCTION, JaxEpisodes, compare, source_policy  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
EXPORTED = ROOT / "results" / "exported" / "pqn_seed0"
needs_export = pytest.mark.skipif(not (EXPORTED / "policy.json").is_file(),
                                  reason="run `python scripts/export_policy.py --headline` first")
FAR = (20.0, 20.0, 0.0)  # a pose far outside the room, to park a robot that is not part of a check


def drive(world: MujocoWorld, commands: list[tuple[float, float]], steps: int) -> set[str]:
    """Send the same commands every 0.1 s for `steps` control steps → the contact kinds seen."""
    kinds: set[str] = set()
    for _ in range(steps):
        world.command(np.array(commands))
        kinds |= world.advance()
    return kinds


@needs_export
def test_first_actions_match_the_jax_world():
    params = draw_geometries("hard", 1)[0]
    jax_ep = JaxEpisodes(source_policy(EXPORTED)).run(params)
    sim = run_episode(LeaderPolicy.load(EXPORTED), params, dataclasses.replace(REPRODUCTION, max_steps=25))
    row = compare(jax_ep, sim)
    assert sim.steps == 25 and row["identical_prefix"] == 25, (jax_ep["actions"][:25], sim.actions)


def test_driving_into_things_makes_contacts_of_that_kind():
    world = MujocoWorld(geo.fixed_geometry(), num_followers=1, robot="ideal")
    world.set_poses(np.array([(2.0, 0.6, -math.pi / 2), FAR]))  # the leader 0.35 m from the bottom wall
    assert drive(world, [(0.0, 0.0), (0.0, 0.0)], 3) == set()  # standing still: no contact
    assert drive(world, [(0.5, 0.0), (0.0, 0.0)], 12) == {"leader_wall"}
    world.set_poses(np.array([FAR, (7.6, 2.0, 0.0)]))  # the follower 0.4 m from the right wall
    assert drive(world, [(0.0, 0.0), (0.45, 0.0)], 12) == {"follower_wall"}
    world.set_poses(np.array([(3.0, 2.0, 0.0), (4.0, 2.0, math.pi)]))  # face to face, 1 m apart
    assert drive(world, [(0.5, 0.0), (0.45, 0.0)], 8) == {"robot_robot"}


def test_servos_follow_the_robot_class():
    pioneer = MujocoWorld(geo.fixed_geometry(), robot="pioneer")  # 0.75 m/s², 2.5 rad/s², no lag
    pioneer.set_poses(np.array([(2.0, 2.0, 0.3), (5.0, 2.0, 0.0)]))
    drive(pioneer, [(0.5, 1.0), (0.0, 0.0)], 1)
    v, omega = pioneer.velocities()[0]
    assert v == pytest.approx(0.075, abs=1e-3) and omega == pytest.approx(0.25, abs=1e-3)  # accel·0.1 s
    sluggish = MujocoWorld(geo.fixed_geometry(), robot="sluggish")  # a 0.1 s lag
    sluggish.set_poses(np.array([(2.0, 2.0, 0.3), (5.0, 2.0, 0.0)]))
    drive(sluggish, [(0.5, 1.0), (0.0, 0.0)], 1)
    assert np.allclose(sluggish.velocities()[0], 0.0)  # not there yet
    drive(sluggish, [(0.5, 1.0), (0.0, 0.0)], 1)
    assert sluggish.velocities()[0, 0] == pytest.approx(0.03, abs=1e-3)  # 0.3 m/s² for 0.1 s


def test_lidar_reads_the_jax_ranges_and_not_its_own_body():
    params = geo.fixed_geometry()
    world = MujocoWorld(params)
    pose = np.array([2.0, 1.7, 1.2])
    world.set_poses(np.array([pose, FAR]))
    want = np.asarray(lidar_scan(jnp.asarray(pose[:2], jnp.float32), jnp.float32(pose[2]), geo.wall_segments(params)))
    assert np.allclose(world.scan(0, "beams", see_robots=False), want, atol=1e-3)
    full = world.scan(0, "full")  # [360], −180° first: the trained beams are rays 120, 126, …, 240
    assert np.allclose(full[120:241:6], want, atol=1e-3)
    assert full.min() > 0.5  # the robot's own cylinder (0.25 m) is not seen


def test_margin_breach_without_contact():
    world = MujocoWorld(geo.fixed_geometry())
    world.set_poses(np.array([(2.0, 0.45, -math.pi / 2), (5.0, 2.0, 0.0)]))  # 0.45 m from the bottom wall
    broken, m = breaches(world, d_coll=0.5)
    assert broken == ["lidar_margin"] and m["lidar_min"] == pytest.approx(0.45, abs=1e-6)
    assert world.contact_kinds() == set()


def test_follower_hears_the_leader_four_steps_late():
    followers = Followers(num_followers=1, delay=4)
    start = np.array([(2.0, 1.7, math.pi / 2), (2.0, 0.8, math.pi / 2)])  # the follower on its target
    for t in range(1, 6):  # steps 1–5 use the start pose: the follower stands still (world.md §6)
        poses = start + np.array([(0.0, 0.05 * (t - 1), 0.0), (0.0, 0.0, 0.0)])
        assert np.allclose(followers.commands(t, poses), 0.0, atol=1e-9)
    poses = start + np.array([(0.0, 0.25, 0.0), (0.0, 0.0, 0.0)])
    assert followers.commands(6, poses)[0, 0] > 0  # step 6 hears the pose of step 1, 0.05 m on


@needs_export
def test_script_writes_its_record(tmp_path):
    out = tmp_path / "run.json"
    cmd = [sys.executable, str(ROOT / "scripts" / "sim2sim.py"), "--policy", str(EXPORTED), "--dynamics", "pioneer",
           "--geometry", "hard", "--episodes", "1", "--jax", "--out", str(out)]
    subprocess.run(cmd, check=True, capture_output=True, cwd=ROOT, timeout=120)
    record = json.loads(out.read_text())
    assert {"command", "git_commit", "cpu"} <= set(record) and record["robot_class"]["accel"] == 0.75
    s = record["summary"]
    assert s["episodes"] == 1 and len(record["rows"]) == 1
    assert sum(s["outcomes"].values()) == 1 and set(s["contacts"]) == {"leader_wall", "follower_wall", "robot_robot"}
    assert record["rows"][0]["jax_outcome"] in s["jax"]["outcomes"] and s["jax"]["success"]["count"] in (0, 1)


@needs_export
def test_video_without_gl_draws_with_matplotlib(tmp_path):
    from PIL import Image

    from lfjax.sim.episode import EpisodeConfig
    from lfjax.sim.video import Recorder

    recorder = Recorder(every=2, backend="matplotlib")  # as where no OpenGL context can be made
    run_episode(LeaderPolicy.load(EXPORTED), geo.fixed_geometry(), EpisodeConfig(max_steps=4), hook=recorder)
    assert recorder.save(tmp_path / "episode.gif") == "matplotlib"
    with Image.open(tmp_path / "episode.gif") as gif:
        assert gif.n_frames == 3  # states 0, 2 and 4
