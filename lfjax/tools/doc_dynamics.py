"""docs/deploying.md's numbers of the leader trained for robot dynamics: its solve (`results/pqn_dynamics_solve.json`),
the transfer matrix (the JAX world under each robot class, `results/dynamics/`, beside the MuJoCo proving ground,
`results/sim2sim/`; what `scripts/transfer_table.py` prints), its targets and the shield under dynamics and faults.
`lfjax.tools.doc_numbers` merges FILES, VALUES and BLOCKS."""

from __future__ import annotations

from collections.abc import Callable

from lfjax.tools.blocks import ROOT, Block, load
from lfjax.tools.doc_deploying import sim
from lfjax.tools.doc_format import pct, pct1, pctg, span, table

FILES = {"dynamics": "results/dynamics"}  # a folder: `<variant>_<class>_<geometry>.json`, the clean key
DYNAMICS = FILES["dynamics"]
SOLVE = "results/pqn_dynamics_solve.json"
CLASSES = ("none", "ideal", "pioneer", "sluggish")  # none: exact (v, ω), the JAX world's nominal robots
MUJOCO = {"pqn": ("pqn_seed0",), "robust_lr_val": ("robust_lr_val_seed0",),
          "pqn_dynamics": tuple(f"pqn_dynamics_seed{k}" for k in range(3))}
SHIELD_RUNS = (("PD", "σ 0.01 m", "sluggish"), ("PD", "σ 0.05 m, 20% of rays dropped", "sluggish_faults"),
               ("path", "σ 0.01 m", "sluggish_path"))


def jax_rates(variant: str, dynamics: str, geometry: str) -> list[float] | None:
    """Each seed's success in the JAX world under one robot class (the clean key), or None where not measured."""
    path = f"{DYNAMICS}/{variant}_{dynamics}_{geometry}.json"
    if not (ROOT / path).is_file():
        return None
    return [m[geometry]["success_rate"] for m in load(path)["results"].values()]


def summaries(variant: str, suffix: str) -> list[dict] | None:
    """The MuJoCo summaries of a variant's exported seeds for one `<class>[_shield|_faults…]` suffix."""
    names = [f"{n}_{suffix}" for n in MUJOCO[variant]]
    if not all((ROOT / f"results/sim2sim/{n}.json").is_file() for n in names):
        return None
    return [sim(n)["summary"] for n in names]


def _mujoco(variant: str, suffix: str) -> tuple[str, str, str] | None:
    """(physical, training rules, episodes with a contact) over a variant's seeds."""
    s = summaries(variant, suffix)
    if s is None:
        return None
    contacts = sum(sum(x["contacts"].values()) for x in s)
    return (span([x["success"]["rate"] for x in s], "", pctg), span([x["training_success"]["rate"] for x in s], "", pctg),
            f"{contacts} / {sum(x['episodes'] for x in s)}")


def _jax_cell(variant: str, dynamics: str, geometry: str) -> str:
    rates = jax_rates(variant, dynamics, geometry)
    return "–" if rates is None else f"{span(rates, '', pctg)} ({len(rates)})"


def transfer_matrix() -> str:
    """Policy × robot class: the JAX world's Hard and fresh success over seeds beside MuJoCo's physical success,
    success under the training rules and the episodes with a contact."""
    out = []
    for variant, names in MUJOCO.items():
        for d in CLASSES:
            m = _mujoco(variant, d) or ("–", "–", "–")
            out.append([f"`{variant}` ({len(names)} in MuJoCo)", d, _jax_cell(variant, d, "hard"),
                        _jax_cell(variant, d, "generalization"), *m])
    return table(["policy", "robot class", "JAX world: Hard (seeds)", "JAX world: fresh (seeds)", "MuJoCo: physical",
                  "MuJoCo: training rules", "MuJoCo: episodes with a contact"], out)


def matrix_files() -> tuple[str, ...]:
    """The files of the transfer matrix that exist: the JAX world's per class and geometry, MuJoCo's per class."""
    jax = [f"{DYNAMICS}/{v}_{d}_{g}.json" for v in MUJOCO for d in CLASSES for g in ("hard", "generalization")]
    mujoco = [f"results/sim2sim/{n}_{d}.json" for names in MUJOCO.values() for n in names for d in CLASSES]
    return tuple(p for p in jax + mujoco if (ROOT / p).is_file())


def shield_table() -> str:
    """Under `sluggish` dynamics in MuJoCo: each policy with the paper's follower or the path-following one, the
    LiDAR nominal or with faults, the shield off and on."""
    out = []
    for variant in MUJOCO:
        for law, lidar, base in SHIELD_RUNS:
            for on in (False, True):
                m = _mujoco(variant, base + ("_shield" if on else ""))
                if m is not None:
                    out.append([f"`{variant}`", law, lidar, "on" if on else "off", *m])
    return table(["policy", "follower law", "LiDAR", "shield", "physical", "training rules", "episodes with a contact"],
                 out)


def shield_files() -> tuple[str, ...]:
    """The files of the shield table that exist: `sluggish` with each follower law and LiDAR, shield off and on."""
    names = [f"results/sim2sim/{n}_{b}{s}.json" for v, ns in MUJOCO.items() for n in ns for _, _, b in SHIELD_RUNS
             for s in ("", "_shield")]
    return tuple(p for p in names if (ROOT / p).is_file())


# -- the targets and the shield on the dynamics-robust leader, seed by seed -------------------------------------------
def per_seed(suffix: str, what: str = "success", target: float | None = None) -> str:
    """`99.5 / 99.0 / **97.0%**`: each `pqn_dynamics` seed's rate, in bold where it misses the target."""
    rates = [s[what]["rate"] for s in summaries("pqn_dynamics", suffix)]
    cells = [pct(x) for x in rates]
    if target is not None:
        cells = [f"**{c}%**" if x < target else c for c, x in zip(cells, rates)]
    text = " / ".join(cells)
    return text if text.endswith("**") else text + "%"


def _misses(suffix: str, target: float) -> str:
    """The seeds under the target and their contacts: `seed 2: 6 follower–wall contacts, the leader none`."""
    out = []
    for k, s in enumerate(summaries("pqn_dynamics", suffix)):
        if s["success"]["rate"] < target:
            c = s["contacts"]
            out.append(f"seed {k}: {c['follower_wall']} follower–wall contacts, the leader "
                       f"{c['leader_wall'] or 'none'}")
    return "; ".join(out)


def _solve(what: str) -> list[float]:
    return [r[what] for r in load(SOLVE)["per_seed"].values()]


def _physical(suffix: str) -> list[float]:
    """Each `pqn_dynamics` seed's physical success in MuJoCo for one `<class>[_…]` suffix."""
    return [s["success"]["rate"] for s in summaries("pqn_dynamics", suffix)]


def _solve_rates() -> list[float]:
    """Every seed's Hard and fresh success on the nominal task (the evaluation key)."""
    return [r[g]["success_rate"] for r in load(SOLVE)["per_seed"].values() for g in ("hard", "generalization")]


def _nominal() -> str:
    """The nominal task on the evaluation key: the lowest seed's Hard and fresh rate."""
    rows = load(SOLVE)["per_seed"].values()
    return " / ".join(pct(min(r[g]["success_rate"] for r in rows)) for g in ("hard", "generalization")) + "%"


def _clean() -> str:
    return (f"Hard {span(jax_rates('pqn_dynamics', 'none', 'hard'), '%', pctg)}, "
            f"fresh {span(jax_rates('pqn_dynamics', 'none', 'generalization'), '%', pctg)}")


def _shield_share(suffix: str, seed: int, reasons: tuple[str, ...]) -> str:
    r = summaries("pqn_dynamics", suffix)[seed]["shield_reasons"]
    return f"{pct1(sum(r.get(k, 0) for k in reasons) / sum(r.values()))}%"


def _breaches(seed: int) -> str:
    off, on = (summaries("pqn_dynamics", s)[seed]["margin_breaches"]["episodes"]
               for s in ("sluggish_faults", "sluggish_faults_shield"))
    return f"{off} → {on} of {summaries('pqn_dynamics', 'sluggish_faults')[seed]['episodes']}"


def _pair(seed: int, what: str = "success") -> str:
    off, on = (summaries("pqn_dynamics", s)[seed][what]["rate"] for s in ("sluggish_faults", "sluggish_faults_shield"))
    return f"{pct(off)} → {pct(on)}%"


def _timeouts(seed: int) -> str:
    s = summaries("pqn_dynamics", "sluggish_faults_shield")[seed]["outcomes"]["timeout"]
    return f"{s} time-outs"


def _slower(seed: int) -> str:
    off, on = (summaries("pqn_dynamics", s)[seed]["time_to_goal_mean"] for s in ("sluggish_faults", "sluggish_faults_shield"))
    return f"{on - off:.0f} s"


VALUES: dict[str, Callable[[], str]] = {
    "pqn_dynamics_solve.wall_s": lambda: span(_solve("wall_s"), " s", "{:.0f}".format),
    "pqn_dynamics_solve.loop_s": lambda: span(_solve("training_loop_wall_s"), " s", "{:.0f}".format),
    "pqn_dynamics_solve.lowest": _nominal,
    "pqn_dynamics_solve.every_seed": lambda: f"{pct(min(_solve_rates()))}%",
    "dynamics.clean": _clean,
    "sim2sim.dynamics_path_lowest": lambda: f"{pct(min(_physical('sluggish_path')))}%",
    "sim2sim.dynamics_sluggish_seeds": lambda: per_seed("sluggish", target=0.98),
    "sim2sim.dynamics_sluggish_misses": lambda: _misses("sluggish", 0.98),
    "sim2sim.dynamics_path_seeds": lambda: per_seed("sluggish_path"),
    "sim2sim.dynamics_pioneer_seeds": lambda: per_seed("pioneer"),
    "sim2sim.dynamics_pioneer_rules": lambda: per_seed("pioneer", "training_success"),
    "sim2sim.dynamics_shield_on": lambda: per_seed("sluggish_shield"),
    "sim2sim.dynamics_shield_off": lambda: per_seed("sluggish"),
    "sim2sim.dynamics_faults_physical": lambda: span([s["success"]["rate"] for s in summaries("pqn_dynamics", "sluggish_faults")],
                                                     "%", pctg),
    "sim2sim.dynamics_faults_rules": lambda: " / ".join(pct1(s["training_success"]["rate"])
                                                        for s in summaries("pqn_dynamics", "sluggish_faults")) + "%",
    "sim2sim.dynamics_faults_stops": lambda: _shield_share("sluggish_faults_shield", 0, ("stop_obstacle",)),
    "sim2sim.dynamics_faults_breaches": lambda: _breaches(0),
    "sim2sim.dynamics_faults_timeouts": lambda: _timeouts(0),
    "sim2sim.dynamics_faults_seed0": lambda: _pair(0),
    "sim2sim.dynamics_faults_slower": lambda: _slower(0),
    "sim2sim.dynamics_faults_seed1": lambda: _pair(1, "training_success"),
}


BLOCKS = {
    "dynamics_transfer_matrix": Block(matrix_files(), transfer_matrix),
    "dynamics_shield": Block(shield_files(), shield_table),
}
