"""docs/platoons.md's tables and numbers up to its one leader for every size, read from `results/platoon/`
(`scripts/platoon_eval.py`, `scripts/string_stability.py`); the leaders trained for every size are
`lfjax.tools.doc_platoon8`'s. `lfjax.tools.doc_numbers` merges FILES, VALUES and BLOCKS."""

from __future__ import annotations

from collections.abc import Callable

from lfjax.tools import platoon_eval
from lfjax.tools.blocks import Block
from lfjax.tools.doc_format import pct0, reader, span, table

FILES = {
    "zero_shot_full": "results/platoon/zero_shot_full.json",
    "trained_full": "results/platoon/trained_full.json",
    "bursts": "results/platoon/bursts.json",
    "bursts_laws": "results/platoon/bursts_laws.json",
    "string_stability": "results/platoon/string_stability.json",
}
f = reader(FILES)


def coord(r: dict, k: str) -> float | int | str:
    """A row's coordinate, with what grids made before it existed ran (no bursts, the `pd` law)."""
    return r.get(k, platoon_eval.ADDED_COORDS[k]) if k in platoon_eval.ADDED_COORDS else r[k]


def select(grid: list[dict], policy: str | None = None, **where) -> list[dict]:
    """The rows of a platoon grid at the given coordinates; `policy` names a variant (all its seeds) or a
    controller."""
    return [r for r in grid if (policy is None or platoon_eval.variant_of(r) == policy)
            and all(coord(r, k) == v for k, v in where.items())]


def rows(key: str, policy: str | None = None, **where) -> list[dict]:
    """`select` on the grid of a key of `FILES`."""
    return select(f(key)["rows"], policy, **where)


def mean(rs: list[dict], metric: str = "success_rate") -> float:
    """The mean of a metric over rows (the seeds of one cell); an empty cell is an error."""
    if not rs:
        raise ValueError("no rows in this cell")
    return sum(r[metric] for r in rs) / len(rs)


def seeds(key: str, policy: str) -> int:
    """How many seeds of a variant a grid holds."""
    return len({r["policy"] for r in rows(key, policy)})


# -- zero-shot: every committed leader on the grid ----------------------------------------------------------
def zero_shot() -> str:
    """The zero-shot grid on Hard, each variant's seeds pooled, N ∈ {1, 3, 4, 6}."""
    picked = [r for r in f("zero_shot_full")["rows"] if r["num_followers"] in (1, 3, 4, 6)]
    return platoon_eval.table(platoon_eval.pool_seeds(picked)).rstrip()


_FRESH = {"geometry": "generalization", "topology": "leader", "success_mode": "platoon", "packet_loss": 0.0}
FRESH_LEADERS = (("PQN ({n} seeds)", "pqn", "range"), ("`robust_lr_val` ({n} seeds)", "robust_lr_val", "lowest"),
                 ("waypoint controller (which does not generalise with one follower either)", "waypoint", None))


def _seed_note(policy: str, n: int, how: str | None) -> str:
    """The spread of one N's seeds: their range, or the lowest seed's rate."""
    per = {r["policy"]: r["success_rate"] for r in rows("zero_shot_full", policy, **_FRESH, num_followers=n)}
    if how == "range":
        return f" (seeds {span(per.values(), '%', pct0)})"
    if how == "lowest":
        low = min(per, key=per.get)
        return f" (seed {low.rpartition('seed')[2]}: {pct0(per[low])}%)"
    return ""


def zero_shot_fresh() -> str:
    """Fresh geometries on the leader's path, platoon mode, no loss: 1, 3 and 6 followers, the seeds' mean."""
    out = []
    for label, policy, how in FRESH_LEADERS:
        cells = [f"{pct0(mean(rows('zero_shot_full', policy, **_FRESH, num_followers=n)))}%" for n in (1, 3, 6)]
        cells[-1] += _seed_note(policy, 6, how)
        out.append([label.format(n=seeds("zero_shot_full", policy)), *cells])
    return table(["leader", "1 follower", "3", "6"], out)


def _gain_range(topology: str, least_n: int) -> str:
    gains = [r["string_gain_max"] for r in rows("zero_shot_full", geometry="hard", topology=topology,
                                                  success_mode="platoon", packet_loss=0.0)
             if r["num_followers"] >= least_n and r["string_gain_max"] is not None]
    return span(gains, "", "{:.2f}".format)


def _predecessor_n3() -> str:
    by = {p: mean(rows("zero_shot_full", p, geometry="hard", topology="predecessor", success_mode="platoon",
                       packet_loss=0.0, num_followers=3)) for p in ("waypoint", "pqn", "robust_lr_val")}
    return span(by.values(), "%", pct0)


def _follower_collides(n: int, follower: int) -> str:
    r, = rows("zero_shot_full", "waypoint", geometry="hard", topology="predecessor", success_mode="platoon",
              packet_loss=0.0, num_followers=n)
    return f"{pct0(r['follower_collision_rate'][follower - 1])}%"


# -- trained for the platoon: attempts 1 and 2 beside the zero-shot leaders, N = 3 --------------------------------
TRAINED = (("waypoint controller", "zero_shot_full", "waypoint"),
           ("PQN ({n} seeds, zero-shot)", "zero_shot_full", "pqn"),
           ("`robust_lr_val` ({n} seeds, zero-shot)", "zero_shot_full", "robust_lr_val"),
           ("`pqn_platoon` (attempt 1, {n} seeds)", "trained_full", "pqn_platoon"),
           ("`pqn_platoon_long` (attempt 2, {n} seeds)", "trained_full", "pqn_platoon_long"))


def _by_loss(key: str, policy: str, losses: tuple[float, ...] = (0.0, 0.1, 0.3), **where) -> str:
    return " / ".join(pct0(mean(rows(key, policy, packet_loss=x, **where))) for x in losses)


def trained() -> str:
    """Platoon success at N = 3 and loss 0 / 10 / 30% of the zero-shot leaders and the two platoon-trained ones."""
    out = []
    for label, key, policy in TRAINED:
        cells = [_by_loss(key, policy, geometry=g, topology=t, num_followers=3, success_mode="platoon")
                 for t in ("predecessor", "leader") for g in ("hard", "generalization")]
        out.append([label.format(n=seeds(key, policy)), *cells])
    return table(["leader", "Hard, `predecessor`", "fresh, `predecessor`", "Hard, `leader` topology",
                  "fresh, `leader` topology"], out)


def _trained_n2(policy: str) -> str:
    """A platoon-trained leader with 2 followers under `predecessor`, Hard, no loss: its seeds' range and mean."""
    rs = rows("trained_full", policy, geometry="hard", topology="predecessor", success_mode="platoon",
              packet_loss=0.0, num_followers=2)
    return f"{span([r['success_rate'] for r in rs], '%', pct0)} by seed (mean {pct0(mean(rs))}%)"


def _fresh_predecessor(key: str, policy: str) -> str:
    rs = rows(key, policy, geometry="generalization", topology="predecessor", success_mode="platoon", packet_loss=0.0,
              num_followers=3)
    return f"{pct0(mean(rs))}%"


# -- bursty loss ----------------------------------------------------------------------------------------------
BURSTY = {"no loss": (0.0, 0.0), "30% independent": (0.3, 0.0), "30% in bursts of 5": (0.3, 5.0)}


def _by_n(key: str, policy: str, ns: tuple[int, ...] = (3, 6, 8), **where) -> str:
    return " / ".join(pct0(mean(rows(key, policy, num_followers=n, **where))) for n in ns) + "%"


def _label(key: str, policy: str) -> str:
    return policy if policy == "waypoint" else f"`{policy}` ({seeds(key, policy)} seeds)"


def bursts() -> str:
    """Hard, platoon success for N = 3 / 6 / 8 without loss, at 30% independent and at 30% in bursts of 5."""
    out = [[_label("bursts", p), t, "3 / 6 / 8",
            *(_by_n("bursts", p, geometry="hard", topology=t, packet_loss=x, burst_length=b)
              for x, b in BURSTY.values())]
           for p, t in (("waypoint", "leader"), ("pqn_platoon_long", "leader"), ("waypoint", "predecessor"))]
    return table(["leader", "topology", "N", *BURSTY], out)


LAW_NAMES = {"pd": "`pd` (the paper's)"}


def bursts_laws() -> str:
    """The same leaders, leader topology, 30% loss, Hard: `pd` against `pd_predict` (in bold under bursts)."""
    out = []
    for p in ("waypoint", "pqn_platoon_long"):
        for law in ("pd", "pd_predict"):
            cells = [_by_n("bursts_laws", p, geometry="hard", follower_law=law, burst_length=b) for b in (0.0, 5.0)]
            if law == "pd_predict":
                cells[1] = f"**{cells[1]}**"
            name = LAW_NAMES.get(law, f"`{law}`") if p == "waypoint" else f"`{law}`"
            out.append([_label("bursts_laws", p), name, *cells])
    return table(["leader", "follower law", "30% independent", "30% in bursts of 5"], out)


def _bursty_fresh(policy: str, law: str) -> str:
    rs = rows("bursts_laws", policy, geometry="generalization", follower_law=law, burst_length=5.0, num_followers=8)
    return f"{pct0(mean(rs))}%"


def _failing(policy: str, law: str, n: int) -> str:
    r = rows("bursts_laws", policy, geometry="hard", follower_law=law, burst_length=5.0, num_followers=n)
    return f"{pct0(1 - mean(r))}%"


# -- string stability, frequency domain ----------------------------------------------------------------------
def _gamma(r: dict) -> str:
    return (f"{r['gain_inf']:.2f} (link {r['peak_link']}, ω {r['peak_frequency']:.2f}) / {r['tail_ratio']:.2f} / "
            f"{r['largest_error_m']:.3f}")


STRING_CHANNELS = {"loss 0": (0.0, 0.0), "loss 0.3": (0.3, 0.0), "loss 0.3 bursts 5": (0.3, 5.0)}


def _string_row(law: str, topology: str, loss: float, burst: float) -> dict:
    r, = [r for r in f("string_stability")["rows"] if (r["follower_law"], r["topology"], r["packet_loss"],
                                                       r["burst_length"]) == (law, topology, loss, burst)]
    return r


def string_stability() -> str:
    """‖Γ‖∞ (where it peaks), the worst follower over the first and the largest amplitude, for `pd`, `pd_predict`
    and `cacc` on both topologies under three channels."""
    out = [[law, t, *(_gamma(_string_row(law, t, *ch)) for ch in STRING_CHANNELS.values())]
           for law in ("pd", "pd_predict", "cacc") for t in ("predecessor", "leader")]
    return table(["law", "topology", *(f"{c}: ‖Γ‖∞ / worst ÷ first / largest, m" for c in STRING_CHANNELS)], out)


def _gain_inf(law: str, topology: str, loss: float, burst: float = 0.0) -> float:
    return _string_row(law, topology, loss, burst)["gain_inf"]


VALUES: dict[str, Callable[[], str]] = {
    "zero_shot_full.min": lambda: f"{f('zero_shot_full')['wall_s'] / 60:.1f} min",
    "zero_shot_full.leader_gains": lambda: _gain_range("leader", 1),
    "zero_shot_full.predecessor_gains": lambda: _gain_range("predecessor", 3),
    "zero_shot_full.predecessor_n3": _predecessor_n3,
    "zero_shot_full.follower3_n3": lambda: _follower_collides(3, 3),
    "trained_full.fresh_predecessor": lambda: (f"{_fresh_predecessor('zero_shot_full', 'pqn')} against "
                                               f"{_fresh_predecessor('trained_full', 'pqn_platoon_long')}"),
    "trained_full.long_n2": lambda: _trained_n2("pqn_platoon_long"),
    "bursts_laws.waypoint_fresh": lambda: f"{_bursty_fresh('waypoint', 'pd')} to {_bursty_fresh('waypoint', 'pd_predict')}",
    "bursts_laws.pqn_fresh": lambda: (f"{_bursty_fresh('pqn_platoon_long', 'pd')} to "
                                      f"{_bursty_fresh('pqn_platoon_long', 'pd_predict')}"),
    "bursts_laws.waypoint_failing": lambda: _failing("waypoint", "pd_predict", 8),
    "string_stability.wall_s": lambda: f"{f('string_stability')['wall_s']:.0f} s",
    "string_stability.cacc_leader": lambda: ", ".join(f"{_gain_inf('cacc', 'leader', *ch):.2f}"
                                                       for ch in STRING_CHANNELS.values()),
    "string_stability.dcacc_blackout": lambda: f"{_gain_inf('dcacc', 'leader', 1.0):.2f}",
    "string_stability.dcacc_messages": lambda: f"{max(_gain_inf('dcacc', 'leader', *ch) for ch in STRING_CHANNELS.values()):.2f}",
    "string_stability.dcacc_blackout_tail": lambda: f"{_string_row('dcacc', 'leader', 1.0, 0.0)['tail_ratio']:.1f}",
    "string_stability.pd_swing": lambda: f"{_string_row('pd', 'predecessor', 0.0, 0.0)['largest_error_m']:.2f} m",
    "string_stability.pd_bursts": lambda: f"{_gain_inf('pd', 'predecessor', 0.3, 5.0):.2f}",
    "string_stability.pd_leader_bursts": lambda: f"{_gain_inf('pd', 'leader', 0.3, 5.0):.2f}",
    "string_stability.cacc_leader_max": lambda: f"{max(_gain_inf('cacc', 'leader', *ch) for ch in STRING_CHANNELS.values()):.2f}",
    "string_stability.cacc_swing": lambda: span([_string_row("cacc", "leader", *ch)["largest_error_m"]
                                                 for ch in STRING_CHANNELS.values()], " m", "{:.2f}".format),
    "string_stability.cacc_predecessor": lambda: span([_gain_inf("cacc", "predecessor", *ch)
                                                       for ch in STRING_CHANNELS.values()], "", "{:.1f}".format),
    "string_stability.cacc_growth": lambda: span([_string_row("cacc", "predecessor", *ch)["tail_ratio"]
                                                  for ch in STRING_CHANNELS.values()], "×", "{:.0f}".format),
}
BLOCKS = {
    "platoon_zero_shot": Block((FILES["zero_shot_full"],), zero_shot),
    "platoon_zero_shot_fresh": Block((FILES["zero_shot_full"],), zero_shot_fresh),
    "platoon_trained": Block((FILES["zero_shot_full"], FILES["trained_full"]), trained),
    "platoon_bursts": Block((FILES["bursts"],), bursts),
    "platoon_bursts_laws": Block((FILES["bursts_laws"],), bursts_laws),
    "platoon_string_stability": Block((FILES["string_stability"],), string_stability),
}
