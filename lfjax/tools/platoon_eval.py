"""What `scripts/platoon_eval.py` runs; the script parses the flags and calls these. The script's own text:

Evaluate policies on platoons (world.md §17): N followers × packet loss × topology × success mode, on Hard
and fresh generalization geometries; write one JSON row per cell (with the command and git commit).
"""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _load(spec: str):
    import lfjax
    from lfjax.baselines import APFController, RandomPolicy, WaypointController

    make = {"waypoint": WaypointController, "apf": APFController, "random": RandomPolicy}
    if spec in make:
        return spec, make[spec]()
    path = Path(spec)
    file = path / "policy.msgpack" if path.is_dir() else path
    if not file.is_file():
        raise ValueError(f"--policy {spec!r} is neither one of {sorted(make)} nor a policy.msgpack (or a folder with one)")
    name = "/".join(file.parent.parts[-2:]) if path.is_dir() or file.name == "policy.msgpack" else file.stem
    return name, lfjax.load_policy(file)


CELL = ("geometry", "num_followers", "packet_loss", "burst_length", "topology", "success_mode",
        "follower_law")  # a row's coordinates


ADDED_COORDS = {"burst_length": 0.0, "follower_law": "pd"}  # what grids made before these coordinates existed ran


def _coord(r: dict, k: str):
    return r.get(k, ADDED_COORDS[k]) if k in ADDED_COORDS else r[k]


def channel_of(r: dict) -> tuple[float, float]:
    """(packet loss, mean burst length; 0: independent losses) of a row."""
    return r["packet_loss"], r.get("burst_length", 0.0)


def channel_label(ch: tuple[float, float]) -> str:
    return f"loss {ch[0]:g}" + (f" in bursts of {ch[1]:g}" if ch[1] else "")


def variant_of(r: dict) -> str:
    """The variant a row's policy belongs to: `<variant>` of `<variant>/seed<k>`, else the policy's name."""
    variant, _, seed = r["policy"].rpartition("/")
    return variant if variant and seed.startswith("seed") else r["policy"]


def pool_seeds(rows: list[dict]) -> list[dict]:
    """Rows of the seeds of one variant (policies named `<variant>/seed<k>`) pooled into one row per cell,
    policy `<variant> (<n> seeds)`: the mean success rate and the mean largest string gain over the seeds;
    other policies pass through unchanged."""
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault((variant_of(r), *(_coord(r, k) for k in CELL)), []).append(r)
    out = []
    for (name, *_), rs in groups.items():
        if len(rs) == 1 and rs[0]["policy"] == name:
            out.append(rs[0])
            continue
        gains = [r["string_gain_max"] for r in rs if r.get("string_gain_max") is not None]
        out.append({**{k: _coord(rs[0], k) for k in CELL}, "policy": f"{name} ({len(rs)} seed{'s' * (len(rs) > 1)})",
                    "success_rate": sum(r["success_rate"] for r in rs) / len(rs),
                    "string_gain_max": sum(gains) / len(gains) if gains else None})
    return out


def table(rows: list[dict], geometry: str = "hard") -> str:
    """Markdown: per policy, topology and N, success (leader mode / platoon mode) at each packet loss, and the
    largest string gain (platoon mode, no loss; ≤ 1: string-stable)."""
    losses = sorted({channel_of(r) for r in rows})
    law = lambda r: "" if r.get("follower_law", "pd") == "pd" else f", {r['follower_law']}"  # noqa: E731
    rows = [{**r, "policy": r["policy"] + law(r)} for r in rows]
    cell = {(r["policy"], r["topology"], r["num_followers"], r["success_mode"], channel_of(r)): r
            for r in rows if r["geometry"] == geometry}
    head = ("| policy | topology | N | " + " | ".join(f"success % {channel_label(x)}: leader / platoon" for x in losses)
            + " | string gain max (platoon, loss 0) |")
    out = [head, "|" + "---|" * (4 + len(losses))]
    keys = sorted({k[:3] for k in cell}, key=lambda k: (list(dict.fromkeys(r["policy"] for r in rows)).index(k[0]), k[1], k[2]))
    for pol, topo, n in keys:
        succ = []
        for x in losses:
            lead, plat = cell.get((pol, topo, n, "leader", x)), cell.get((pol, topo, n, "platoon", x))
            succ.append(" / ".join("–" if r is None else f"{100 * r['success_rate']:.0f}" for r in (lead, plat)))
        g = cell.get((pol, topo, n, "platoon", losses[0]))
        gain = "–" if g is None or g.get("string_gain_max") is None else f"{g['string_gain_max']:.2f}"
        out.append(f"| {pol} | {topo} | {n} | " + " | ".join(succ) + f" | {gain} |")
    return "\n".join(out) + "\n"


def figure(rows: list[dict], path: Path, geometry: str = "hard") -> None:
    """Platoon success and the largest string gain against N, per policy and topology (no packet loss)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from lfjax.viz import save_figure

    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.4))
    sel = [r for r in rows if r["geometry"] == geometry and r["packet_loss"] == 0.0 and r["success_mode"] == "platoon"]
    for i, pol in enumerate(dict.fromkeys(r["policy"] for r in sel)):
        for topo, style in (("predecessor", "-"), ("leader", "--")):
            pts = sorted(((r["num_followers"], r) for r in sel if r["policy"] == pol and r["topology"] == topo),
                         key=lambda x: x[0])
            if not pts:
                continue
            ns = [n for n, _ in pts]
            a.plot(ns, [100 * r["success_rate"] for _, r in pts], style, marker="o", color=f"C{i}", label=f"{pol}, {topo}")
            gains = [(n, r["string_gain_max"]) for n, r in pts if r.get("string_gain_max") is not None]
            if gains:
                b.plot(*zip(*gains), style, marker="o", color=f"C{i}")
    a.set(xlabel="followers N", ylabel="platoon success, % (every robot out)", ylim=(-3, 103), title=f"{geometry}, no loss")
    b.axhline(1.0, color="0.5", lw=0.8)
    b.set(xlabel="followers N", ylabel="max string gain ‖e_i‖/‖e_{i−1}‖", title="≤ 1: string-stable")
    a.legend(fontsize=6)
    save_figure(fig, path, (a, b))


def law_table(rows: list[dict]) -> str:
    """Markdown, one row per leader (its seeds pooled: the mean) × follower law × N, platoon success mode:
    platoon success % on each geometry under each channel, then robot–robot collisions % and the largest
    string gain on the first geometry under the last channel."""
    rows = [r for r in rows if r["success_mode"] == "platoon"]
    geos = list(dict.fromkeys(r["geometry"] for r in rows))
    chans = sorted({channel_of(r) for r in rows})
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault((variant_of(r), _coord(r, "follower_law"), r["num_followers"], r["geometry"], channel_of(r)),
                          []).append(r)
    mean = lambda rs, k: sum(r[k] for r in rs) / len(rs)  # noqa: E731
    head = ("| leader (seeds) | law | N | " + " | ".join(f"{g}: {channel_label(c)}" for g in geos for c in chans)
            + f" | robot–robot collisions %, {geos[0]}, {channel_label(chans[-1])} | string gain max, same |")
    out = [head, "|" + "---|" * (5 + len(geos) * len(chans))]
    for name, law, n in dict.fromkeys(k[:3] for k in groups):
        got = [groups.get((name, law, n, g, c)) for g in geos for c in chans]
        last = groups.get((name, law, n, geos[0], chans[-1]))
        gains = [r["string_gain_max"] for r in last or [] if r.get("string_gain_max") is not None]
        seeds = len(got[0] or [])
        out.append(f"| {name} ({seeds}) | {law} | {n} | "
                   + " | ".join("–" if rs is None else f"{100 * mean(rs, 'success_rate'):.1f}" for rs in got)
                   + " | " + ("–" if last is None else f"{100 * mean(last, 'collision_robots_rate'):.1f}")
                   + " | " + (f"{sum(gains) / len(gains):.2f}" if gains else "–") + " |")
    return "\n".join(out) + "\n"


def law_figure(rows: list[dict], path: Path) -> None:
    """Platoon success against N, one panel per geometry, one colour per follower law, one line style per
    channel; every leader's seeds pooled (the mean)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from lfjax.viz import save_figure

    rows = [r for r in rows if r["success_mode"] == "platoon"]
    geos = list(dict.fromkeys(r["geometry"] for r in rows))
    laws = list(dict.fromkeys(_coord(r, "follower_law") for r in rows))
    chans = sorted({channel_of(r) for r in rows})
    fig, axes = plt.subplots(1, len(geos), figsize=(4.6 * len(geos), 3.6), squeeze=False)
    for ax, g in zip(axes[0], geos):
        for i, law in enumerate(laws):
            for c, style in zip(chans, ("-", "--", ":")):
                sel = [r for r in rows if r["geometry"] == g and _coord(r, "follower_law") == law and channel_of(r) == c]
                ns = sorted({r["num_followers"] for r in sel})
                ys = [100 * sum(r["success_rate"] for r in sel if r["num_followers"] == n)
                      / len([r for r in sel if r["num_followers"] == n]) for n in ns]
                ax.plot(ns, ys, style, marker="o", color=f"C{i}", label=f"{law}, {channel_label(c)}")
        ax.set(xlabel="followers N", ylabel="platoon success, %", title=g, ylim=(-3, 103))
    axes[0][0].legend(fontsize=6)
    save_figure(fig, path, axes[0])
