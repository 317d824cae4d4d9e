"""Rows, totals and a printed table for proving-ground runs (what `scripts/sim2sim.py` writes)."""

from __future__ import annotations

import dataclasses
from collections import Counter
from typing import Any

import numpy as np

from lfjax.env.params import EnvParams
from lfjax.evaluation.evaluator import wilson_interval
from lfjax.sim.episode import BREACH_LABELS, PRECEDENCE, EpisodeResult
from lfjax.sim.model import ROBOT_MASS, ROBOT_RADIUS, TIMESTEP, RobotClass
from lfjax.sim.mujoco_world import CONTACT_KINDS, SUBSTEPS

DT = 0.1  # s, the control step


def geometry_row(params: EnvParams) -> dict[str, float]:
    """The drawn geometry and start pose as plain floats (rounded to 0.1 mm / 0.1 mrad)."""
    keys = ("wall_y", "gap_x", "gap_width", "door_y", "door_width", "start_x", "start_y", "start_theta")
    return {k: round(float(np.asarray(getattr(params, k))), 4) for k in keys}


def episode_row(i: int, params: EnvParams, r: EpisodeResult, seconds: float) -> dict[str, Any]:
    """One episode's JSON row (no per-step traces)."""
    return {"episode": i, **geometry_row(params), "outcome": r.outcome, "steps": r.steps, "contacts": r.contacts,
            "training_outcome": r.training_outcome, "training_steps": r.training_steps,
            "first_breach": r.first_breach, "breach_step": r.breach_step, "lidar_min": round(r.lidar_min, 4),
            "leader_clearance_min": round(r.leader_clearance_min, 4),
            "follower_clearance_min": round(r.follower_clearance_min, 4),
            "robot_distance_min": round(r.robot_distance_min, 4),
            "time_to_goal": round(r.steps * DT, 1) if r.success else None, "shield": r.shield_reasons,
            "seconds": round(seconds, 3)}


def _rate(k: int, n: int) -> dict[str, Any]:
    return {"rate": k / n, "count": k, "ci95": list(wilson_interval(k, n))}


def _spread(values: list[float]) -> dict[str, float]:
    return {"min": round(float(np.min(values)), 4), "mean": round(float(np.mean(values)), 4)}


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Totals over episode rows: success (physical and under the training rules), outcomes, episodes ending in
    each contact kind, margin breaches by first rule broken, smallest distances, time to goal, wall time."""
    n = len(rows)
    breach = Counter(r["first_breach"] for r in rows if r["first_breach"] is not None)
    t_goal = [r["time_to_goal"] for r in rows if r["time_to_goal"] is not None]
    shield = Counter()
    for r in rows:
        shield.update(r["shield"])
    return {
        "episodes": n,
        "success": _rate(sum(r["outcome"] == "success" for r in rows), n),
        "training_success": _rate(sum(r["training_outcome"] == "success" for r in rows), n),
        "outcomes": {k: sum(r["outcome"] == k for r in rows) for k in PRECEDENCE},
        "training_outcomes": {k: sum(r["training_outcome"] == k for r in rows) for k in PRECEDENCE},
        "contacts": {k: sum(k in r["contacts"] for r in rows) for k in CONTACT_KINDS},
        "margin_breaches": {"episodes": sum(breach.values()), **{k: breach.get(k, 0) for k in BREACH_LABELS}},
        "lidar_min": _spread([r["lidar_min"] for r in rows]),
        "leader_clearance_min": _spread([r["leader_clearance_min"] for r in rows]),
        "follower_clearance_min": _spread([r["follower_clearance_min"] for r in rows]),
        "robot_distance_min": _spread([r["robot_distance_min"] for r in rows]),
        "time_to_goal_mean": round(float(np.mean(t_goal)), 2) if t_goal else None,
        "shield_reasons": dict(sorted(shield.items())),
        "wall_time_s": round(sum(r["seconds"] for r in rows), 1),
        "jax": _jax_totals(rows),
    }


def _jax_totals(rows: list[dict[str, Any]]) -> dict[str, Any] | None:
    """The JAX world's totals on the same episodes (rows with `jax_outcome`), None without them."""
    if not rows or "jax_outcome" not in rows[0]:
        return None
    n = len(rows)
    return {"success": _rate(sum(r["jax_outcome"] == "success" for r in rows), n),
            "outcomes": {k: sum(r["jax_outcome"] == k for r in rows) for k in PRECEDENCE},
            "agrees_with_training_outcome": sum(r["jax_outcome"] == r["training_outcome"] for r in rows)}


def world_record(robot: RobotClass, dynamics: str) -> dict[str, Any]:
    """The physical constants of a run: the robot class's numbers and the model's."""
    return {"dynamics": dynamics, "robot_class": dataclasses.asdict(robot), "mass_kg": ROBOT_MASS,
            "radius_m": ROBOT_RADIUS, "timestep_s": TIMESTEP, "substeps": SUBSTEPS, "control_dt_s": DT}


def table(label: str, s: dict[str, Any]) -> str:
    """A printed summary: one header line, one line of numbers."""
    br = s["margin_breaches"]
    head = (f"{'run':<44} {'n':>4} {'success':>8} {'train-rule':>10} {'leader-wall':>11} {'follower-wall':>13} "
            f"{'robot-robot':>11} {'breaches':>8} {'min lidar':>9} {'min clear':>9} {'s':>6}")
    c = s["contacts"]
    row = (f"{label:<44} {s['episodes']:>4} {s['success']['rate']:>8.1%} {s['training_success']['rate']:>10.1%} "
           f"{c['leader_wall']:>11} {c['follower_wall']:>13} {c['robot_robot']:>11} {br['episodes']:>8} "
           f"{s['lidar_min']['min']:>9.3f} {s['leader_clearance_min']['min']:>9.3f} {s['wall_time_s']:>6.1f}")
    return head + "\n" + row
