"""docs/platoons.md's tables and numbers of the leaders trained for every platoon size (`platoon8_cacc_val`, then
`platoon8_val`) and of the follower laws under them, read from `results/platoon/` and the runs' `eval_all.json`
(`scripts/platoon_eval.py`, `scripts/platoon_contacts.py`). `lfjax.tools.doc_numbers` merges FILES, VALUES and
BLOCKS."""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable

from lfjax.tools import platoon_eval
from lfjax.tools.blocks import Block
from lfjax.tools.doc_format import joined, pct, pct0, pct1, reader, span, table
from lfjax.tools.doc_platoons import mean, select

FILES = {
    "platoon8_sizes_cacc": "results/platoon/platoon8_sizes_cacc.json",
    "platoon8_sizes": "results/platoon/platoon8_sizes.json",
    "platoon8_target_cacc": "results/platoon/platoon8_target_cacc.json",
    "platoon8_target": "results/platoon/platoon8_target.json",
    "platoon8_blackout": "results/platoon/platoon8_blackout.json",
    "side_by_side_cacc": "results/platoon/side_by_side_cacc.json",
    "side_by_side": "results/platoon/side_by_side.json",
    "side_by_side_blackout": "results/platoon/side_by_side_blackout.json",
    "contacts": "results/platoon/contacts.json",
    "platoon8_eval": "results/runs/platoon8/eval_all.json",
    "platoon8_cacc_val_eval": "results/runs/platoon8_cacc_val/eval_all.json",
    "platoon8_val_eval": "results/runs/platoon8_val/eval_all.json",
}
f = reader(FILES)
CHANNELS = {"no loss": (0.0, 0.0), "30% independent": (0.3, 0.0), "30% in bursts of 5": (0.3, 5.0)}


def rows(key: str, policy: str | None = None, **where) -> list[dict]:
    """`lfjax.tools.doc_platoons.select` on the grid of a key of `FILES`."""
    return select(f(key)["rows"], policy, **where)


def per_seed(key: str, metric: str = "success_rate", **where) -> dict[str, float]:
    """Seed number → the metric of its one row at the given coordinates."""
    return {r["policy"].rpartition("seed")[2]: r[metric] for r in rows(key, **where)}


def _over_seeds(key: str, metric: str = "success_rate", geometry: str = "hard", fmt: Callable = pct1) -> str:
    """The seeds' range of one metric on one geometry, in %: `lo–hi%`."""
    return span(per_seed(key, metric, geometry=geometry).values(), "%", fmt)


def _seed_min(key: str, seed: str, channels: tuple[str, ...], **where) -> tuple[float, int]:
    """A seed's lowest rate over the channels and every N, and the N it is at."""
    rs = [r for c in channels for r in rows(key, "platoon8_val", packet_loss=CHANNELS[c][0],
                                               burst_length=CHANNELS[c][1], **where)
          if r["policy"].endswith(f"seed{seed}")]
    low = min(rs, key=lambda r: r["success_rate"])
    return low["success_rate"], low["num_followers"]


# -- the cacc leaders: every size, the target setting, the laws side by side ------------------------------------
def sizes(key: str = "platoon8_sizes_cacc") -> str:
    """Platoon success per seed, channel and N = 1..8 on Hard."""
    out = []
    for channel, (loss, burst) in CHANNELS.items():
        for seed in sorted(per_seed(key, packet_loss=loss, burst_length=burst, num_followers=1)):
            cells = [pct1(per_seed(key, packet_loss=loss, burst_length=burst, num_followers=n)[seed]) for n in range(1, 9)]
            out.append([seed, channel, *cells])
    return table(["seed", "channel", *(f"N = {n}" for n in range(1, 9))], out)


def _gains(r: dict) -> str:
    return span(r["string_gain"], "", "{:.2f}".format)


def target_cacc() -> str:
    """The target setting (8 followers, 30% in bursts of 5) under `cacc`, per seed: success, collisions, link gains."""
    hard, fresh = ({r["policy"]: r for r in rows("platoon8_target_cacc", geometry=g)} for g in ("hard", "generalization"))
    out = [[p.rpartition("seed")[2], f"{pct1(h['success_rate'])}%", f"{pct1(h['collision_robots_rate'])}%",
            f"{pct1(h['collision_follower_rate'])}%", _gains(h), f"{pct1(fresh[p]['success_rate'])}%",
            f"{pct1(fresh[p]['collision_robots_rate'])}%", f"{pct1(fresh[p]['collision_follower_rate'])}%"]
           for p, h in hard.items()]
    return table(["seed", "Hard: platoon success", "robot–robot collisions", "follower–wall", "link gains (time domain)",
                  "fresh: platoon success", "robot–robot", "follower–wall"], out)


def side_by_side_cacc() -> str:
    """The three laws with the cacc leaders: `lfjax.tools.platoon_eval.law_table`, as `render --by-law` writes it."""
    return platoon_eval.law_table(f("side_by_side_cacc")["rows"]).rstrip()


def _rate(key: str, metric: str = "success_rate", fmt: Callable[[float], str] = pct1, **where) -> str:
    """The seeds' mean of one cell, as a percentage."""
    return f"{fmt(mean(rows(key, **where), metric))}%"


def _law(law: str, n: int, g: str = "hard", burst: float = 5.0, metric: str = "success_rate",
         fmt: Callable[[float], str] = pct1) -> str:
    return _rate("side_by_side_cacc", metric, fmt, follower_law=law, num_followers=n, geometry=g, packet_loss=0.3,
                 burst_length=burst)


def _best(key: str, geometry: str) -> str:
    by = per_seed(key, geometry=geometry)
    seed = max(by, key=by.get)
    return f"{pct1(by[seed])}% (seed {seed})"


def _per_1000(key: str, geometry: str = "hard") -> str:
    return span(per_seed(key, "collision_robots_rate", geometry=geometry).values(), "", lambda x: f"{1000 * x:.0f}")


def _all_gains(key: str, what: str = "string_gain") -> str:
    rs = rows(key, geometry="hard")
    xs = [x for r in rs for x in r["string_gain"]] if what == "string_gain" else [r["string_gain_max"] for r in rs]
    return span(xs, "", "{:.2f}".format)


def _sizes_hole(key: str, seed: str, n: int, fail: bool = False) -> str:
    x = per_seed(key, packet_loss=0.0, burst_length=0.0, num_followers=n)[seed]
    return f"{pct0(1 - x)}%" if fail else f"{pct1(x)}%"


# -- the dcacc leaders -------------------------------------------------------------------------------------------
def targets() -> str:
    """The target settings with `dcacc` per seed, bursty and with every message lost, and the cacc leaders before."""
    cols = (("platoon8_target", "hard", "success_rate"), ("platoon8_target", "hard", "collision_robots_rate"),
            ("platoon8_target", "generalization", "success_rate"), ("platoon8_blackout", "hard", "success_rate"),
            ("platoon8_blackout", "hard", "collision_robots_rate"),
            ("platoon8_blackout", "generalization", "success_rate"),
            ("platoon8_blackout", "generalization", "collision_follower_rate"))
    by = [per_seed(key, metric, geometry=g) for key, g, metric in cols]
    out = [[s, *(f"{pct1(b[s])}%" for b in by)] for s in sorted(by[0])]
    before = [_over_seeds("platoon8_target_cacc", m, geometry=g)
              for g, m in (("hard", "success_rate"), ("hard", "collision_robots_rate"),
                           ("generalization", "success_rate"))]
    out.append(["before (`cacc`, `platoon8_target_cacc.json`)", *before,
                f"{_blackout_cacc()} (the followers stand still)", "", "", ""])
    return table(["seed", "30% in bursts of 5, Hard", "robot–robot", "fresh", "every message lost, Hard", "robot–robot",
                  "fresh", "follower–wall, fresh"], out)


def _blackout_cacc() -> str:
    """`cacc` followers with every message lost, 8 of them, Hard (the dcacc leaders; the followers stand still)."""
    return _rate("side_by_side_blackout", fmt=pct, follower_law="cacc", num_followers=8, geometry="hard")


def _rear(counts: Counter) -> str:
    """`8: 24, 6–7: 13, 2 and 4: 1 each`: the last follower, the two before it, the rest."""
    parts = [f"8: {counts.pop('8', 0)}", f"6–7: {counts.pop('6', 0) + counts.pop('7', 0)}"]
    rest = sorted(counts, key=int)
    if rest and len(set(counts.values())) == 1:
        parts.append(f"{joined(rest)}: {counts[rest[0]]} each")
    elif rest:
        parts += [f"{k}: {counts[k]}" for k in rest]
    return ", ".join(parts)


def contacts() -> str:
    """Every robot–robot collision of the start fold, per leader and law: counts, when, the pair's rear follower."""
    out = []
    for law, label in (("cacc", "`platoon8_cacc_val`, `cacc` (before)"), ("dcacc", "`platoon8_val`, `dcacc`")):
        rs = [r for r in f("contacts")["rows"] if r["follower_law"] == law]
        total = sum(r["count"] for r in rs)
        when = Counter()
        rear = Counter()
        for r in rs:
            when.update({int(k): v for k, v in r["by_second"].items()})
            rear.update(r["by_rear_follower"])
        early = sum(v for k, v in when.items() if 3 <= k <= 6)
        late = [k for k in when if not 3 <= k <= 6]
        cells = ([f"3–6 s: {early} of {total}; the rest at {min(late)}–{max(late)} s", _rear(rear)] if total else ["", ""])
        out.append([label, ", ".join(str(r["count"]) for r in rs), *cells])
    return table(["leaders, law", "collisions (3 × 300 episodes)", "when (s: count)",
                  "the pair's rear follower (index: count)"], out)


SIDE_BY_SIDE = (("pd", 8), ("pd_predict", 8), ("cacc", 8), ("dcacc", 8), ("cacc", 4), ("dcacc", 4))


def side_by_side() -> str:
    """The four laws with the dcacc leaders at N = 8 and 4: bursts and every message lost."""
    def cell(key: str, law: str, n: int, g: str, metric: str = "success_rate") -> str:
        return pct1(mean(rows(key, follower_law=law, num_followers=n, geometry=g, packet_loss=1.0 if "blackout" in key
                              else 0.3, burst_length=0.0 if "blackout" in key else 5.0), metric))

    out = [[law, str(n), cell("side_by_side", law, n, "hard"), cell("side_by_side", law, n, "generalization"),
            cell("side_by_side", law, n, "hard", "collision_robots_rate"), cell("side_by_side_blackout", law, n, "hard"),
            cell("side_by_side_blackout", law, n, "generalization")] for law, n in SIDE_BY_SIDE]
    return table(["law", "N", "Hard, 30% in bursts of 5", "fresh, the same", "robot–robot %, Hard, bursts",
                  "Hard, every message lost", "fresh, the same"], out)


def _blackout_fresh(up_to: int, least: int = 1) -> str:
    """`dcacc` followers with every message lost on fresh geometries: the range over N from `least` to `up_to`."""
    return span([mean(rows("side_by_side_blackout", follower_law="dcacc", num_followers=n, geometry="generalization"))
                 for n in (1, 2, 4, 6, 8) if least <= n <= up_to], "%", pct1)


def _eval(key: str, g: str) -> list[float]:
    return [m[g]["success_rate"] for m in f(key)["results"].values()]


VALUES: dict[str, Callable[[], str]] = {
    "platoon8_target.hard": lambda: _over_seeds("platoon8_target", geometry="hard", fmt=pct),
    "platoon8_target.fresh": lambda: _over_seeds("platoon8_target", geometry="generalization", fmt=pct),
    "platoon8_target.seeds": lambda: str(len(per_seed("platoon8_target", geometry="hard"))),
    "platoon8_blackout.hard": lambda: _over_seeds("platoon8_blackout", geometry="hard", fmt=pct),
    "platoon8_eval.fresh": lambda: joined([f"{pct1(x)}%" for x in _eval("platoon8_eval", "generalization") if x > 0]),
    "platoon8_cacc_val_eval.hard": lambda: " / ".join(pct(x) for x in _eval("platoon8_cacc_val_eval", "hard")) + "%",
    "platoon8_cacc_val_eval.fresh": lambda: " / ".join(pct1(x) for x in _eval("platoon8_cacc_val_eval", "generalization")) + "%",
    "platoon8_val_eval.fresh": lambda: span(_eval("platoon8_val_eval", "generalization"), "%", pct1),
    "platoon8_sizes_cacc.seed1_min": lambda: f"{pct1(_seed_min('platoon8_sizes_cacc', '1', ('no loss', '30% independent'))[0])}%",
    "platoon8_sizes_cacc.seed1_lossless": lambda: f"{pct1(_seed_min('platoon8_sizes_cacc', '1', ('no loss',))[0])}%",
    "platoon8_sizes_cacc.seed2_n5": lambda: _sizes_hole("platoon8_sizes_cacc", "2", 5, fail=True),
    "platoon8_sizes_cacc.seed2_n6": lambda: _sizes_hole("platoon8_sizes_cacc", "2", 6, fail=True),
    "platoon8_sizes_cacc.seed2_hole": lambda: _sizes_hole("platoon8_sizes_cacc", "2", 6),
    "platoon8_target_cacc.seed0_failing": lambda: f"{pct0(1 - per_seed('platoon8_target_cacc', geometry='hard')['0'])}%",
    "platoon8_target_cacc.hard_best": lambda: _best("platoon8_target_cacc", "hard"),
    "platoon8_target_cacc.fresh_best": lambda: _best("platoon8_target_cacc", "generalization"),
    "platoon8_target_cacc.hard": lambda: _over_seeds("platoon8_target_cacc", geometry="hard"),
    "platoon8_target_cacc.fresh": lambda: _over_seeds("platoon8_target_cacc", geometry="generalization"),
    "platoon8_target_cacc.robots_per_1000": lambda: _per_1000("platoon8_target_cacc"),
    "platoon8_target_cacc.link_gains": lambda: _all_gains("platoon8_target_cacc"),
    "platoon8_target_cacc.largest_gains": lambda: _all_gains("platoon8_target_cacc", "max"),
    "platoon8_target_cacc.robots": lambda: _over_seeds("platoon8_target_cacc", "collision_robots_rate",
                                                       geometry="hard", fmt=pct0),
    "platoon8_target_cacc.follower_fresh": lambda: _over_seeds("platoon8_target_cacc", "collision_follower_rate",
                                                               geometry="generalization", fmt=pct0),
    "side_by_side_cacc.pd_n2": lambda: _law("pd", 2, fmt=pct0),
    "side_by_side_cacc.pd_n8": lambda: _law("pd", 8),
    "side_by_side_cacc.pd_robots_n8": lambda: _law("pd", 8, metric="collision_robots_rate"),
    "side_by_side_cacc.pd_predict_n8": lambda: _law("pd_predict", 8),
    "side_by_side_cacc.cacc_up_to_4": lambda: span([mean(rows("side_by_side_cacc", follower_law="cacc", num_followers=n,
                                                              geometry="hard", packet_loss=0.3, burst_length=5.0))
                                                    for n in (2, 4)], "%", pct1),  # N = 1: no platoon to hold
    "side_by_side_cacc.cacc_n8": lambda: _law("cacc", 8),
    "side_by_side_cacc.cacc_robots_n8": lambda: _law("cacc", 8, metric="collision_robots_rate"),
    "side_by_side_cacc.fresh_n8": lambda: (f"{_law('cacc', 8, 'generalization')}, against "
                                           f"{_law('pd_predict', 8, 'generalization')} and {_law('pd', 8, 'generalization')}"),
    "platoon8_target.wall_s": lambda: f"{f('platoon8_target')['wall_s']:.0f} s and {f('platoon8_blackout')['wall_s']:.0f} s",
    "platoon8_target.robots_per_1000": lambda: _per_1000("platoon8_target"),
    "platoon8_target.largest_gains": lambda: _all_gains("platoon8_target", "max"),
    "platoon8_target.follower_fresh": lambda: _over_seeds("platoon8_target", "collision_follower_rate",
                                                          geometry="generalization"),
    "platoon8_target.leader_fresh": lambda: _over_seeds("platoon8_target", "collision_leader_rate", geometry="generalization"),
    "platoon8_blackout.fresh": lambda: _over_seeds("platoon8_blackout", geometry="generalization"),
    "platoon8_blackout.largest_gains": lambda: _all_gains("platoon8_blackout", "max"),
    "platoon8_blackout.follower_fresh": lambda: _over_seeds("platoon8_blackout", "collision_follower_rate",
                                                            geometry="generalization", fmt=pct0),
    "platoon8_sizes.wall_s": lambda: f"{f('platoon8_sizes')['wall_s']:.0f} s",
    "platoon8_sizes.lossless": lambda: f"{pct(min(r['success_rate'] for r in rows('platoon8_sizes', packet_loss=0.0)))}%",
    "platoon8_sizes.lowest": lambda: f"{pct1(min(r['success_rate'] for r in rows('platoon8_sizes')))}%",
    "contacts.wall_s": lambda: f"{f('contacts')['wall_s']:.0f} s",
    "side_by_side_blackout.cacc_hard8": _blackout_cacc,
    "side_by_side_blackout.fresh_up_to_6": lambda: _blackout_fresh(6),
    "side_by_side_blackout.fresh_n8": lambda: _blackout_fresh(8, 8),
}
BLOCKS = {
    "platoon8_sizes_cacc": Block((FILES["platoon8_sizes_cacc"],), sizes),
    "platoon8_target_cacc": Block((FILES["platoon8_target_cacc"],), target_cacc),
    "platoon_side_by_side_cacc": Block((FILES["side_by_side_cacc"],), side_by_side_cacc),
    "platoon8_targets": Block((FILES["platoon8_target"], FILES["platoon8_blackout"], FILES["platoon8_target_cacc"],
                               FILES["side_by_side_blackout"]), targets),
    "platoon_contacts": Block((FILES["contacts"],), contacts),
    "platoon_side_by_side": Block((FILES["side_by_side"], FILES["side_by_side_blackout"]), side_by_side),
}
