"""docs/deploying.md's tables and numbers up to the MuJoCo proving ground's transfer: the fuzzers, the DDS
latency, the sensor-fault grids and the fault-robust leader, the reproduction check and the headline policies'
transfer (`scripts/fuzz_shield.py`, `fuzz_nodes.py`, `bench_dds.py`, `robustness.py`, `sim2sim.py`); the
dynamics-robust leader is `lfjax.tools.doc_dynamics`'s. `lfjax.tools.doc_numbers` merges FILES, VALUES and BLOCKS."""

from __future__ import annotations

from collections.abc import Callable

from lfjax.tools.blocks import Block, load
from lfjax.tools.doc_format import joined, pct, pct0, pct1, reader, span, table

FILES = {
    "fuzz_shield": "results/fuzz_shield.json",
    "fuzz_nodes": "results/fuzz_nodes.json",
    "bench_dds": "results/bench_dds.json",
    "robustness": "results/robustness/robustness.json",
    "pqn_faults_ramp_long_eval": "results/runs/pqn_faults_ramp_long/eval_all.json",
    "pqn_faults_snapshots_eval": "results/runs/pqn_faults_snapshots/eval_all.json",
    "pqn_faults_ramp_eval": "results/runs/pqn_faults_ramp/eval_all.json",
}
f = reader(FILES)
SIM2SIM = "results/sim2sim"
HEADLINE = ("pqn_seed0", "robust_lr_val_seed0")  # the headline policies driven through MuJoCo
CLASSES = ("ideal", "pioneer", "sluggish")


def sim(name: str) -> dict:
    """One `results/sim2sim/<name>.json`."""
    return load(f"{SIM2SIM}/{name}.json")


def _count(n: int) -> str:
    return f"{n:,}"


# -- the fuzzers and the wire ----------------------------------------------------------------------------------
def dds() -> str:
    """Scan → `cmd_vel` latency percentiles over Cyclone DDS, per `tick_on`."""
    labels = {"scan": "`scan`: the scan triggers the step", "timer": "`timer`: the 10 Hz timer, not aligned to the scans"}
    out = [[label, *(f"{f('bench_dds')['tick_on'][mode]['scan_to_received_ms'][q]:.1f} ms" for q in ("p50", "p90", "p99", "max"))]
           for mode, label in labels.items()]
    return table(["`tick_on`", "p50", "p90", "p99", "max"], out)


# -- sensor faults ---------------------------------------------------------------------------------------------
FAULT_ROWS = (("none", 0.0), ("lidar_noise", 0.1), ("dropout_max_range", 0.2), ("dropout_max_range", 0.4),
              ("dropout_zero", 0.2), ("dropout_zero", 0.4), ("scan_offset", 0.1), ("scan_offset", 0.2),
              ("omega_noise", 0.4), ("slip", 0.3), ("slip", 0.5), ("latency", 2), ("latency", 3),
              ("odom_drift", 0.005), ("odom_drift", 0.01))
FAULT_RUNS = ("pqn", "robust_lr_val", "pqn_faults_ramp_long")


def fault(run: str, name: str, level: float, geometry: str) -> list[float]:
    """Each seed's success under one fault level (`none`: every fault at 0)."""
    grid = f("robustness")["results"][run]["lidar_noise" if name == "none" else name]
    return grid[geometry][grid["levels"].index(level)]


def _mean(xs: list[float]) -> float:
    return sum(xs) / len(xs)


def _both(run: str, name: str, level: float, fmt: Callable[[float], str] = pct1) -> str:
    return " / ".join(fmt(_mean(fault(run, name, level, g))) for g in ("hard", "generalization"))


def faults() -> str:
    """Each fault alone at two levels: the seeds' mean Hard / fresh success of the nominal learners and the
    fault-robust leader (in bold)."""
    results = f("robustness")["results"]
    out = []
    for name, level in FAULT_ROWS:
        unit = results["pqn"]["lidar_noise" if name == "none" else name]["unit"]
        cells = [_both(run, name, level) for run in FAULT_RUNS]
        out.append([name, "–" if name == "none" else f"{level:g} ({unit})", *cells[:-1], f"**{cells[-1]}**"])
    n = {run: len(results[run]["seeds"]) for run in FAULT_RUNS}
    return table(["fault (alone)", "level", f"PQN, {n['pqn']} seeds: Hard / fresh %",
                  f"`robust_lr_val`, {n['robust_lr_val']} seeds: Hard / fresh %",
                  f"fault-robust `pqn_faults_ramp_long`, {n['pqn_faults_ramp_long']} seeds: Hard / fresh %"], out)


def _every_seed_hard(name: str, level: float) -> str:
    return f" (every seed ≥ {pct0(min(fault('pqn_faults_ramp_long', name, level, 'hard')))}% on Hard)"


def _lowest_seed(name: str, level: float) -> str:
    hard = fault("pqn_faults_ramp_long", name, level, "hard")
    k = hard.index(min(hard))
    return f" (seed {k} at {pct0(hard[k])}%)"


AGAINST = (("scan offset 0.2 rad", "scan_offset", 0.2, _every_seed_hard),
           ("40% of beams reading 0", "dropout_zero", 0.4, None),
           ("slip 0.5", "slip", 0.5, None),
           ("3 steps of latency", "latency", 3, None),
           ("20% of beams reading max range", "dropout_max_range", 0.2, None),
           ("40% of beams reading max range", "dropout_max_range", 0.4, _lowest_seed),
           ("odometry drift 1 cm per step", "odom_drift", 0.01, lambda *_: " (still costs it a quarter)"))


def against_nominal() -> str:
    """The fault-robust leader against the nominal PQN where they differ, Hard / fresh %."""
    out = []
    for label, name, level, note in AGAINST:
        robust = _both("pqn_faults_ramp_long", name, level, pct0) + "%" + (note(name, level) if note else "")
        last = name == "odom_drift"  # the nominal drift row as the table above gives it
        nominal = _both("pqn", name, level, pct1 if last else pct0) + "%" + (" (the table above)" if last else "")
        out.append([label, robust, nominal])
    return table(["fault", "fault-robust", "nominal PQN"], out)


def _eval_faults(g: str, sep: str = " / ") -> str:
    return sep.join(pct(m[g]["success_rate"]) for m in f("pqn_faults_ramp_long_eval")["results"].values()) + "%"


def _easy_fail() -> str:
    (seed, m), = [(s, m) for s, m in f("pqn_faults_ramp_long_eval")["results"].items() if m["easy"]["success_rate"] < 0.99]
    return f"{seed.replace('seed', 'seed ')}: {pct1(m['easy']['success_rate'])}%"


# -- the MuJoCo proving ground: reproduction and transfer of the headline policies ------------------------------------
REPRODUCTION = (("ideal", "ideal", "nominal (exact (v, ω))"), ("ideal_vs_jax_ideal", "ideal", "`ideal`, 50 substeps (2 ms)"),
                ("kinematic_diagnostic", "near-kinematic", "nominal (exact (v, ω))"))


def _diverged(s: dict) -> str:
    return (f"{pct1(s['identical_step_share'])}%, step {s['first_divergence_median']:g} ({s['first_divergence_min']}), "
            f"{s['episodes_identical']} / {s['episodes']}")


def reproduction() -> str:
    """The MuJoCo world against the JAX world's own greedy episodes: identical steps, first divergence, outcomes."""
    out = []
    for policy in HEADLINE:
        d = sim(f"reproduction_{policy}")
        for key, mujoco, jax in REPRODUCTION:
            hard, fresh = (d[key][g]["summary"] for g in ("hard", "generalization"))
            agree = round(hard["outcome_agreement"] * hard["episodes"] + fresh["outcome_agreement"] * fresh["episodes"])
            out.append([f"`{policy}`", mujoco, jax, _diverged(hard), _diverged(fresh),
                        f"{agree} / {hard['episodes'] + fresh['episodes']}"])
    return table(["policy", "MuJoCo class", "JAX world", "Hard: identical steps, first divergence, episodes identical "
                  "to the end", "fresh: the same", "outcomes agree"], out)


def _rate(r: dict) -> str:
    lo, hi = r["ci95"]
    return f"{pct0(r['rate'])}% ({pct0(lo)}–{pct0(hi)}%)"


def transfer() -> str:
    """The headline policies per robot class, with and without the shield: MuJoCo's outcomes beside the JAX world's."""
    out = []
    for policy in HEADLINE:
        for cls in CLASSES:
            for shield in ("", "_shield"):
                s = sim(f"{policy}_{cls}{shield}")["summary"]
                c = s["contacts"]
                out.append([f"`{policy}`", cls, "on" if shield else "off", _rate(s["success"]),
                            f"{pct0(s['training_success']['rate'])}%", _rate(s["jax"]["success"]) if s.get("jax") else "–",
                            f"{c['leader_wall']} / {c['follower_wall']} / {c['robot_robot']}",
                            str(s["margin_breaches"]["episodes"]), f"{s['lidar_min']['min']:.2f}",
                            f"{s['time_to_goal_mean']:.1f}"])
    return table(["policy", "class", "shield", "success", "under training rules", "JAX world", "contacts", "breaches",
                  "min LiDAR", "time to goal"], out)


def transfer_files() -> tuple[str, ...]:
    """The files of the transfer table: each headline policy per robot class, without and with the shield."""
    return tuple(f"{SIM2SIM}/{p}_{c}{s}.json" for p in HEADLINE for c in CLASSES for s in ("", "_shield"))


def _times(suffixes: tuple[str, ...], what: str = "run") -> str:
    """The range of the headline runs' wall times (`run`: the whole command; `episodes`: its MuJoCo episodes); the
    runs with the shield are the ones made without `--jax`."""
    runs = [sim(f"{p}_{c}{s}") for p in HEADLINE for c in CLASSES for s in suffixes]
    return span([r["summary"]["wall_time_s"] if what == "episodes" else r["wall_time_s"] for r in runs], " s",
                "{:.1f}".format)


def _drop(run: str, name: str, level: float) -> float:
    """What a fault level costs a run on Hard: the seeds' mean without faults less with it."""
    return _mean(fault(run, "none", 0.0, "hard")) - _mean(fault(run, name, level, "hard"))


def _hard(key: str) -> list[float]:
    """Each seed's Hard success in a run's `eval_all.json`."""
    return [m["hard"]["success_rate"] for m in f(key)["results"].values()]


def _summary(policy: str, cls: str, shield: bool = False) -> dict:
    return sim(f"{policy}_{cls}{'_shield' if shield else ''}")["summary"]


def _series(policy: str, what: str) -> str:
    """`100, 98 and 36%`: one policy's rate over the classes (`jax`: the JAX world's, else MuJoCo's)."""
    rates = [(_summary(policy, c)["jax"]["success"] if what == "jax" else _summary(policy, c)[what])["rate"]
             for c in CLASSES]
    return joined([pct0(x) for x in rates]) + "%"


def _each(what: Callable[[dict], float | int], cls: str, shield: bool = False, fmt: Callable = str) -> str:
    """`27 and 29`: one number of each headline policy's run (one, where they agree)."""
    xs = list(dict.fromkeys(fmt(what(_summary(p, cls, shield))) for p in HEADLINE))
    return " and ".join(xs)


def _shield_share(reasons: tuple[str, ...]) -> list[float]:
    """The share of the leader's commands the shield gave one of the reasons, per headline run with rate limits that
    bind (`pioneer`, `sluggish`)."""
    out = []
    for p in HEADLINE:
        for c in ("pioneer", "sluggish"):
            r = _summary(p, c, True)["shield_reasons"]
            out.append(sum(r.get(k, 0) for k in reasons) / sum(r.values()))
    return out


def _off_on(policy: str, cls: str, what: Callable[[dict], float | int], fmt: Callable = pct0) -> tuple[str, str]:
    return fmt(what(_summary(policy, cls))), fmt(what(_summary(policy, cls, True)))


def _repro(setting: str, what: str, fmt: Callable = pct0) -> str:
    xs = [sim(f"reproduction_{p}")[setting][g]["summary"][what] for p in HEADLINE for g in ("hard", "generalization")]
    return span(xs, "", fmt)


def _physical(s: dict) -> float:
    return s["success"]["rate"]


def _rules(s: dict) -> float:
    return s["training_success"]["rate"]


TRANSFER_PROSE = {
    "sim2sim.light_physical": lambda: span([_physical(_summary(p, c)) for p in HEADLINE for c in ("ideal", "pioneer")],
                                           "%", pct0),
    "sim2sim.light_rules": lambda: span([_rules(_summary(p, c)) for p in HEADLINE for c in ("ideal", "pioneer")],
                                        "%", pct0),
    "sim2sim.sluggish_breaches": lambda: _each(lambda s: s["margin_breaches"]["episodes"], "sluggish"),
    "sim2sim.sluggish_lidar_rule": lambda: _each(lambda s: s["margin_breaches"]["lidar_margin"], "sluggish"),
    "sim2sim.sluggish_contacts": lambda: _each(lambda s: sum(s["contacts"].values()), "sluggish"),
    "sim2sim.jax_pqn": lambda: _series("pqn_seed0", "jax"),
    "sim2sim.jax_robust": lambda: _series("robust_lr_val_seed0", "jax"),
    "sim2sim.rules_pqn": lambda: _series("pqn_seed0", "training_success"),
    "sim2sim.rules_robust": lambda: _series("robust_lr_val_seed0", "training_success"),
    "sim2sim.sluggish_agree": lambda: _each(lambda s: s["jax"]["agrees_with_training_outcome"], "sluggish"),
    "sim2sim.rate_limited": lambda: span(_shield_share(("rate_limited",)), "%", pct0),
    "sim2sim.clearance_acts": lambda: f"{pct1(max(_shield_share(('slow', 'stop_obstacle'))))}%",
    "sim2sim.shield_pqn": lambda: " to ".join(_off_on("pqn_seed0", "sluggish", _physical)) + "%",
    "sim2sim.shield_robust": lambda: (" → ".join(_off_on("robust_lr_val_seed0", "sluggish", _physical)) + "%, leader–wall "
                                      "contacts " + " → ".join(_off_on("robust_lr_val_seed0", "sluggish",
                                                                       lambda s: s["contacts"]["leader_wall"], str))),
    "sim2sim.shield_rules": lambda: " and ".join(" → ".join(_off_on(p, "sluggish", _rules)) + "%" for p in HEADLINE),
    "sim2sim.shield_pioneer": lambda: " → ".join(_off_on("pqn_seed0", "pioneer", _rules)) + "%",
    "sim2sim.pqn_sluggish_ci": lambda: f"{pct0(_physical(_summary('pqn_seed0', 'sluggish')))}% is "
                                       f"{span(_summary('pqn_seed0', 'sluggish')['success']['ci95'], '%', pct0)}",
    "sim2sim.robust_shielded": lambda: span([_physical(_summary("robust_lr_val_seed0", "sluggish", s)) for s in (False, True)],
                                            "%", pct0),
    "sim2sim.same_dynamics_steps": lambda: _repro("ideal_vs_jax_ideal", "identical_step_share") + "%",
    "sim2sim.same_dynamics_identical": lambda: _repro("ideal_vs_jax_ideal", "episodes_identical", str),
    "sim2sim.kinematic_steps": lambda: _repro("kinematic_diagnostic", "identical_step_share") + "%",
    "robustness.zero_loss": lambda: pct0(_drop('pqn', 'dropout_zero', 0.2)),
}


VALUES: dict[str, Callable[[], str]] = {
    **TRANSFER_PROSE,
    **{f"fuzz_shield.{k}": (lambda k=k: _count(f("fuzz_shield")[k]))
       for k in ("exceptions", "out_of_limit", "non_finite", "unusable_scan_not_stopped")},
    "fuzz_nodes.nodes": lambda: _count(f("fuzz_nodes")["episodes"]),
    "fuzz_nodes.ticks": lambda: _count(f("fuzz_nodes")["ticks"]),
    "fuzz_nodes.failures": lambda: _count(sum(f("fuzz_nodes")[k] for k in ("exceptions", "internal_errors"))),
    "fuzz_nodes.bad_commands": lambda: _count(sum(f("fuzz_nodes")[k] for k in ("out_of_limit", "non_finite",
                                                                                "rate_limit_violations"))),
    "fuzz_nodes.not_stopped": lambda: _count(sum(v for k, v in f("fuzz_nodes").items() if k.endswith("_not_stopped"))),
    "fuzz_nodes.published": lambda: (f"{_count(f('fuzz_nodes')['commands_published'])} published "
                                     f"({_count(f('fuzz_nodes')['nonzero_commands'])} non-zero)"),
    "bench_dds.node_p50": lambda: f"{f('bench_dds')['tick_on']['scan']['scan_to_published_ms']['p50']:.1f} ms",
    "robustness.offset_01": lambda: (f"PQN {_both('pqn', 'scan_offset', 0.1, pct0)}%, "
                                     f"the DQN {_both('robust_lr_val', 'scan_offset', 0.1, pct0)}%"),
    "pqn_faults_ramp_long_eval.hard": lambda: _eval_faults("hard"),
    "pqn_faults_ramp_long_eval.fresh": lambda: _eval_faults("generalization"),
    "pqn_faults_ramp_long_eval.easy": _easy_fail,
    "pqn_faults_snapshots_eval.hard": lambda: span(_hard("pqn_faults_snapshots_eval")),
    "pqn_faults_ramp_eval.lowest": lambda: f"{pct(min(_hard('pqn_faults_ramp_eval')))}%",
    "sim2sim.runs_without_jax": lambda: _times(("_shield",)),
    "sim2sim.runs_with_jax": lambda: _times(("",)),
    "sim2sim.mujoco_episodes": lambda: _times(("", "_shield"), "episodes"),
    "sim2sim.reproduction_s": lambda: " and ".join(f"{sim(f'reproduction_{p}')['wall_time_s']:.1f}" for p in HEADLINE) + " s",
}
BLOCKS = {
    "deploying_dds": Block((FILES["bench_dds"],), dds),
    "deploying_faults": Block((FILES["robustness"],), faults),
    "deploying_against_nominal": Block((FILES["robustness"],), against_nominal),
    "deploying_reproduction": Block(tuple(f"{SIM2SIM}/reproduction_{p}.json" for p in HEADLINE), reproduction),
    "deploying_transfer": Block(transfer_files(), transfer),
}
