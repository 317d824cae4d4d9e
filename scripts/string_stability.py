#!/usr/bin/env python
"""‖Γ(jω)‖∞ of each follower law (world.md §17, `lfjax.evaluation.string_stability`): the leader drives straight on open
ground at 0.25 + 0.1·sin(ω t) m/s for each ω, and each link's spacing-error amplitude is read at ω; writes one
JSON row per law × topology × channel (with the command, commit and CPU) and a figure.

    python scripts/string_stability.py --out results/platoon/string_stability.json \\
        --figure results/figures/string_stability.png --table results/platoon/string_stability.md
    python scripts/string_stability.py --followers 3 --law pd --topology predecessor --frequencies 3 \\
        --out runs/ss.json
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import time
from pathlib import Path


def rows(args) -> list[dict]:
    import jax
    import numpy as np

    from lfjax.env import geometry as geo
    from lfjax.env.config import EnvConfig
    from lfjax.evaluation.string_stability import Excitation, link_gains, spacing_amplitudes, tail_ratio

    freqs = np.geomspace(args.lowest, args.highest, args.frequencies)
    excitation = Excitation(warmup_s=args.warmup_s, periods=args.periods)
    out = []
    for law in args.law:
        for topology in args.topology:
            for loss, burst in args.channel:
                cfg = EnvConfig(num_followers=args.followers, follower_law=law, follower_topology=topology,
                                bursts=burst > 0)
                params = geo.fixed_geometry(delay_min=2 if loss else 4, packet_loss=loss, burst_length=burst)
                amp = spacing_amplitudes(cfg, freqs, excitation, params, jax.random.PRNGKey(args.key))  # [F, N]
                gains = link_gains(amp)  # [F, N − 1]
                f, link = np.unravel_index(int(np.argmax(gains)), gains.shape) if gains.size else (0, 0)
                row = {"follower_law": law, "topology": topology, "num_followers": args.followers,
                       "packet_loss": loss, "burst_length": burst, "frequencies": freqs.round(5).tolist(),
                       "amplitude": amp.round(6).tolist(), "gain": gains.round(4).tolist(),
                       "gain_inf": float(gains.max()) if gains.size else None, "tail_ratio": tail_ratio(amp),
                       "largest_error_m": float(amp.max()),
                       "peak_frequency": float(freqs[f]), "peak_link": int(link) + 2}
                out.append(row)
                print(f"{law:>10} {topology:>11} loss {loss:g} bursts {burst:g}: ‖Γ‖∞ ≈ {row['gain_inf']:.3f} "
                      f"(link {row['peak_link']}, ω = {row['peak_frequency']:.3f} rad/s); worst follower / follower 1 "
                      f"{row['tail_ratio']:.2f}, largest error {row['largest_error_m']:.3f} m", flush=True)
    return out


def figure(rows: list[dict], path: Path) -> None:
    """Left: the largest link gain at each frequency; right: each follower's largest spacing-error amplitude
    over the frequencies, along the platoon. One colour per law × topology, one line style per channel."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from lfjax.viz import save_figure

    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.8))
    names = list(dict.fromkeys((r["follower_law"], r["topology"]) for r in rows))
    styles = {ch: s for ch, s in zip(dict.fromkeys((r["packet_loss"], r["burst_length"]) for r in rows), ("-", "--", ":", "-."))}
    for r in rows:
        colour = f"C{names.index((r['follower_law'], r['topology']))}"
        ch = (r["packet_loss"], r["burst_length"])
        label = f"{r['follower_law']}, {r['topology']}, loss {ch[0]:g}" + (f" bursts {ch[1]:g}" if ch[1] else "")
        gains, amp = np.asarray(r["gain"]), np.asarray(r["amplitude"])
        a.plot(r["frequencies"], gains.max(1), styles[ch], color=colour, marker=".", label=label)
        b.plot(np.arange(1, amp.shape[1] + 1), amp.max(0), styles[ch], color=colour, marker="o")
    a.axhline(1.0, color="0.5", lw=0.8)
    a.set(xscale="log", xlabel="leader speed frequency ω, rad/s", ylabel="max over links |Γ_i(jω)|",
          title="≤ 1: string-stable", ylim=(0, None))
    b.set(xlabel="follower i", ylabel="max over ω of |E_i(jω)|, m", title="spacing error along the platoon")
    a.legend(fontsize=6)
    save_figure(fig, path, (a, b))


def table(rows: list[dict]) -> str:
    """Markdown, one row per law × topology: ‖Γ‖∞ (and where it peaks), the worst follower's amplitude over
    follower 1's and the largest amplitude, per channel."""
    chans = list(dict.fromkeys((r["packet_loss"], r["burst_length"]) for r in rows))
    label = lambda c: f"loss {c[0]:g}" + (f" bursts {c[1]:g}" if c[1] else "")  # noqa: E731
    head = "| law | topology | " + " | ".join(f"{label(c)}: ‖Γ‖∞ / worst ÷ first / largest, m" for c in chans) + " |"
    out = [head, "|" + "---|" * (2 + len(chans))]
    cell = {(r["follower_law"], r["topology"], r["packet_loss"], r["burst_length"]): r for r in rows}
    for law, topo in dict.fromkeys((r["follower_law"], r["topology"]) for r in rows):
        got = [cell.get((law, topo, *c)) for c in chans]
        out.append(f"| {law} | {topo} | " + " | ".join(
            "–" if r is None else f"{r['gain_inf']:.2f} (link {r['peak_link']}, ω {r['peak_frequency']:.2f}) / "
            f"{r['tail_ratio']:.2f} / {r['largest_error_m']:.3f}" for r in got) + " |")
    return "\n".join(out) + "\n"


def channel(spec: str) -> tuple[float, float]:
    loss, _, burst = spec.partition(":")
    return float(loss), float(burst or 0.0)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--followers", type=int, default=8)
    ap.add_argument("--law", nargs="+", default=["pd", "pd_predict", "cacc", "dcacc"], help="EnvConfig.follower_law")
    ap.add_argument("--topology", nargs="+", default=["predecessor", "leader"])
    ap.add_argument("--channel", nargs="+", type=channel, default=[(0.0, 0.0), (0.3, 0.0), (0.3, 5.0), (1.0, 0.0)],
                    help="LOSS[:BURST] per channel (a lossy one has delays 2..4 steps; 0.3:5 = 30%% in bursts of 5)")
    ap.add_argument("--frequencies", type=int, default=12, help="log-spaced frequencies from --lowest to --highest")
    ap.add_argument("--lowest", type=float, default=0.05, help="rad/s")
    ap.add_argument("--highest", type=float, default=2.0, help="rad/s")
    ap.add_argument("--warmup-s", type=float, default=60.0, help="s at constant speed before the excitation")
    ap.add_argument("--periods", type=int, default=3, help="whole periods of the slowest frequency analysed")
    ap.add_argument("--key", type=int, default=0, help="the env key (the channel's draws)")
    ap.add_argument("--out", required=True)
    ap.add_argument("--figure", default=None)
    ap.add_argument("--table", default=None, help="also write the rows as a Markdown table here")
    args = ap.parse_args(argv)
    if not 1 <= args.followers <= 8:
        ap.error(f"--followers must be in [1, 8], got {args.followers}")
    if not 0 < args.lowest <= args.highest or args.frequencies < 1:
        ap.error("need 0 < --lowest <= --highest and --frequencies >= 1")

    import dataclasses

    from lfjax.evaluation.string_stability import Excitation
    from lfjax.provenance import stamp

    t0 = time.time()
    out = rows(args)
    record = {**stamp("python scripts/string_stability.py " + " ".join(shlex.quote(a) for a in argv)),
              "wall_s": round(time.time() - t0, 1),
              "excitation": dataclasses.asdict(Excitation(warmup_s=args.warmup_s, periods=args.periods)), "rows": out}
    path = Path(args.out)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(record, indent=1) + "\n")
    if args.figure:
        figure(out, Path(args.figure))
    if args.table:
        Path(args.table).write_text(table(out))
    print(f"wrote {path}" + "".join(f" and {x}" for x in (args.figure, args.table) if x))
    return 0


if __name__ == "__main__":
    sys.exit(main())
