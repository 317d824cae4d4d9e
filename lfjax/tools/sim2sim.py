"""What `scripts/sim2sim.py` runs; the script parses the flags and calls these. The script's own text:

Drive an exported leader policy through `lfjax_runtime` in the MuJoCo proving ground (`lfjax.sim`) and
report what happens, physically and under lfjax's training rules. Writes a JSON record.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]


def _args(argv: list[str] | None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--policy", type=Path, required=True, help="an exported policy folder")
    ap.add_argument("--dynamics", choices=("ideal", "pioneer", "sluggish"), default="ideal")
    ap.add_argument("--geometry", choices=("hard", "generalization"), default="generalization")
    ap.add_argument("--episodes", type=int, default=50)
    ap.add_argument("--seed", type=int, default=0, help="which set of geometry draws")
    ap.add_argument("--followers", type=int, default=1, help="followers in a predecessor chain (world.md §17)")
    ap.add_argument("--lidar-noise", type=float, default=0.01, help="σ of the range noise, m")
    ap.add_argument("--beam-dropout", type=float, default=0.0,
                    help="probability each ray is dropped (reads 0 or +inf, evenly), in [0, 1]")
    ap.add_argument("--shield", action="store_true", help="pass the leader's commands through SafetyShield")
    ap.add_argument("--follower-law", choices=("pd", "path"), default="pd",
                    help="pd: the paper's law on the received pose; path: the same law on the leader's received path")
    ap.add_argument("--jax", action="store_true",
                    help="also run each episode in the JAX world under the same robot class and LiDAR noise")
    ap.add_argument("--video", type=Path, default=None, help="a GIF of the first episode")
    ap.add_argument("--reproduce", action="store_true", help="the reproduction check against the JAX world")
    ap.add_argument("--out", type=Path, default=None, help="JSON file to write")
    args = ap.parse_args(argv)
    if args.episodes < 1:
        ap.error("--episodes must be ≥ 1")
    if not 1 <= args.followers <= 8:
        ap.error("--followers must be in [1, 8]")
    if not (args.lidar_noise >= 0 and math.isfinite(args.lidar_noise)):
        ap.error(f"--lidar-noise must be in [0, inf), got {args.lidar_noise}")
    if not 0 <= args.beam_dropout <= 1:
        ap.error(f"--beam-dropout must be in [0, 1], got {args.beam_dropout}")
    return args


def _shown(path: Path) -> str:
    """A path as the record shows it: relative to the repository when inside it."""
    try:
        return str(path.resolve().relative_to(ROOT))
    except ValueError:
        return str(path)


def transfer(args: argparse.Namespace) -> dict[str, Any]:
    """The transfer run → its record (without the provenance stamp)."""
    import numpy as np

    from lfjax.sim import EpisodeConfig, LeaderPolicy, run_episode
    from lfjax.sim import report as rep
    from lfjax.sim.draws import SIM2SIM_KEY, draw_geometries
    from lfjax.sim.episode import robot_shield
    from lfjax.sim.model import RobotClass

    policy = LeaderPolicy.load(args.policy)
    jax_world = _jax_world(args) if args.jax else None
    cfg = EpisodeConfig(dynamics=args.dynamics, lidar="full", lidar_noise=args.lidar_noise, shield=args.shield,
                        num_followers=args.followers, beam_dropout=args.beam_dropout, follower_law=args.follower_law)
    rng = np.random.default_rng(args.seed)
    rows, backend = [], None
    for i, params in enumerate(draw_geometries(args.geometry, args.episodes, args.seed)):
        recorder = _recorder() if (args.video is not None and i == 0) else None
        t = time.perf_counter()
        result = run_episode(policy, params, cfg, rng, hook=recorder)
        rows.append(rep.episode_row(i, params, result, time.perf_counter() - t))
        if jax_world is not None:  # the same geometry in the JAX world: its outcome is under the training rules
            rows[-1]["jax_outcome"] = jax_world.run(params, seed=1_000 * args.seed + i)["outcome"]
        if recorder is not None:
            backend = recorder.save(args.video)
    summary = rep.summarise(rows)
    label = f"{args.policy.name} {args.dynamics} {args.geometry}" + (" shield" if args.shield else "")
    print(rep.table(label, summary))
    return {"policy": _shown(args.policy), **rep.world_record(RobotClass.preset(args.dynamics), args.dynamics),
            "geometry": args.geometry, "geometry_key": SIM2SIM_KEY, "seed": args.seed, "episodes": args.episodes,
            "lidar": {"layout": "full", "rays": 360, "noise_m": args.lidar_noise, "sees_robots": True,
                      "beam_dropout": args.beam_dropout},
            "followers": args.followers, "follower_delay_steps": cfg.delay, "follower_law": args.follower_law,
            "shield": args.shield,
            "shield_config": dataclasses.asdict(robot_shield(RobotClass.preset(args.dynamics))) if args.shield else None,
            "jax_world": None if jax_world is None else {"dynamics": args.dynamics, "lidar_noise_m": args.lidar_noise},
            "video": None if args.video is None else {"file": _shown(args.video), "drawn_by": backend},
            "summary": summary, "rows": rows}


def _jax_world(args: argparse.Namespace) -> Any:
    """The JAX world of the folder's source run, under the same robot class (default substeps) and noise."""
    from lfjax.env.dynamics import preset
    from lfjax.sim.reproduce import JaxEpisodes, source_policy

    return JaxEpisodes(source_policy(args.policy), preset(args.dynamics), args.lidar_noise)


def _recorder() -> Any:
    from lfjax.sim.video import Recorder

    return Recorder()


def reproduction(args: argparse.Namespace) -> dict[str, Any]:
    """The reproduction check → its record (without the provenance stamp)."""
    from lfjax.env.dynamics import preset
    from lfjax.sim.draws import SIM2SIM_KEY, draw_geometries
    from lfjax.sim.model import RobotClass
    from lfjax.sim.reproduce import REPRODUCTION, reproduce, summarise

    kinematic = dataclasses.replace(REPRODUCTION, dynamics=RobotClass(1e4, 1e4, 0.0, 0.0))
    # name → (the MuJoCo episode's config, the JAX world's dynamics: None = exact (v, ω)); 50 substeps = 2 ms
    comparisons = {"ideal": (REPRODUCTION, None),
                   "ideal_vs_jax_ideal": (REPRODUCTION, preset("ideal", substeps=50)),
                   "kinematic_diagnostic": (kinematic, None)}
    out: dict[str, Any] = {}
    for name, (cfg, jax_dynamics) in comparisons.items():
        robot = RobotClass.preset(cfg.dynamics) if isinstance(cfg.dynamics, str) else cfg.dynamics
        out[name] = {"mujoco_robot_class": dataclasses.asdict(robot),
                     "jax_dynamics": None if jax_dynamics is None else dataclasses.asdict(jax_dynamics)}
        for geometry in ("hard", "generalization"):
            t = time.perf_counter()
            rows = reproduce(args.policy, draw_geometries(geometry, args.episodes, args.seed), cfg, jax_dynamics)
            s = summarise(rows) | {"wall_time_s": round(time.perf_counter() - t, 1)}
            print(f"{name:<22} {geometry:<15} identical steps before divergence {s['identical_step_share']:.1%}, "
                  f"episodes identical {s['episodes_identical']}/{s['episodes']}, outcomes agree "
                  f"{s['outcome_agreement']:.0%}")
            out[name][geometry] = {"summary": s, "rows": rows}
    return {"policy": _shown(args.policy), "geometry_key": SIM2SIM_KEY, "seed": args.seed,
            "episodes_per_geometry": args.episodes,
            "settings": {"lidar": "beams (the JAX world's 21 over ±60°), walls only", "noise_m": 0.0,
                         "follower_delay_steps": REPRODUCTION.delay}, **out}
