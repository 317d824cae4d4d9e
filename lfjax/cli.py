"""The `lfjax` command: `lfjax train | evaluate | rollout | sweep | launch | export | figures` (`lfjax --help`,
`lfjax train --help`).

    lfjax train                                        # the default: PQN solves the task (about 2 min on 2 cores)
    lfjax train --config pqn --set pqn.total_env_steps=200000 --print-config
    lfjax train --config paper --seed 0..4 --out runs/full [--resume]
    lfjax evaluate --policy runs/pqn --geometry all --episodes 500
    lfjax evaluate --policy waypoint --geometry hard

The same flags everywhere: `--config` (a shipped name or a YAML path), `--seed` (`0..4`, `0,2,5`, `3`),
`--policy` (a run folder, a seed folder or a baseline controller), `--out`, `--episodes`. `scripts/run.py`
and `scripts/evaluate.py` are this module's `train` and `evaluate`. Every bad flag is one line naming the
field and the allowed range, before anything is compiled or written.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

DEFAULT_CONFIG = "pqn"
# Copies of lfjax.env.geometry's SOLVED_GEOMETRIES (what `train` reports at the end) and GEOMETRIES, so that
# `lfjax --help` answers without importing jax; tests/test_cli.py keeps them equal.
EVAL_GEOMETRIES = ("hard", "generalization")
GEOMETRIES = ("easy", "medium", "hard", "generalization")
CONTROLLERS = ("waypoint", "apf", "random")
DYNAMICS = ("ideal", "pioneer", "sluggish")  # lfjax.env.dynamics.PRESETS (tests/test_dynamics.py keeps them equal)


def runs_dir() -> Path:
    """Where runs go by default: `$LFJAX_RUNS`, else `./runs`."""
    return Path(os.environ.get("LFJAX_RUNS") or "runs")


def compile_cache() -> Path | None:
    """Turn on JAX's persistent compilation cache, so that a program compiled once on this machine (the training
    chunk: ≈ 8 s on 2 cores) loads in a fraction of that the next time: `$LFJAX_COMPILE_CACHE` (a folder, or
    `off`), default `~/.cache/lfjax/jax`; JAX's own `JAX_COMPILATION_CACHE_DIR`, if set, wins. → the folder."""
    if os.environ.get("JAX_COMPILATION_CACHE_DIR"):
        return Path(os.environ["JAX_COMPILATION_CACHE_DIR"])
    where = os.environ.get("LFJAX_COMPILE_CACHE") or str(Path.home() / ".cache" / "lfjax" / "jax")
    if where == "off":
        return None
    import jax

    jax.config.update("jax_compilation_cache_dir", where)  # the same executable: the same bits
    return Path(where)


# ----------------------------------------------------------------------------------------------------------
# train


def train_parser(prog: str = "lfjax train") -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog=prog, description="Train one config for one or more seeds (vmapped).")
    ap.add_argument("--config", default=DEFAULT_CONFIG, help="a shipped config name (pqn, paper, quick, …) or a YAML path")
    ap.add_argument("--seed", default="0", help="'0..4' (inclusive), '0,2,5' or '3'")
    ap.add_argument("--set", action="append", default=[], metavar="KEY.PATH=VALUE",
                    help="override a config field, typed by its dataclass (repeatable): --set pqn.lr=3e-4")
    ap.add_argument("--episodes", type=int, default=None, help="the DQN's episode budget per seed (PQN: pqn.total_env_steps)")
    ap.add_argument("--snapshot-every", type=int, default=None, metavar="K",
                    help="save a policy snapshot every K chunks (seed<k>/snapshots/), for validation curves; "
                         "training is the same program, the same bits")
    ap.add_argument("--sweep", action="append", default=[], metavar="KEY.PATH=V1,V2,…",
                    help="train every value (× every other --sweep, × every seed) in the same program, each a member "
                         "with its own folder <out>/<key>=<value>/seed<k>/ (repeatable; PQN: pqn.lr, pqn.lam, "
                         "pqn.eps_*, pqn.lr_final)")
    ap.add_argument("--out", default=None, help="output folder (default: $LFJAX_RUNS/<config name>, $LFJAX_RUNS=./runs)")
    ap.add_argument("--resume", action="store_true", help="continue the run in --out from its latest checkpoint")
    ap.add_argument("--print-config", action="store_true", help="print the resolved config as YAML and exit")
    ap.add_argument("--tensorboard", action="store_true", help="also write TensorBoard scalars (seed<k>/tensorboard/)")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    ap.add_argument("--eval-episodes", type=int, default=500,
                    help="greedy episodes per seed on Hard and fresh geometries once training ends (0: none)")
    return ap


def resolve_train_config(args: argparse.Namespace):
    """The validated TrainConfig of `train`'s flags (config, --set, --episodes), refusing a flag the learner ignores."""
    from lfjax.config import load_config
    from lfjax.overrides import check_overrides_used, parse_overrides

    overrides, flags = parse_overrides(args.set), {}
    if args.episodes is not None:
        if args.episodes <= 0:
            raise ValueError(f"--episodes must be an int in [1, inf), got {args.episodes}")
        overrides["episodes"], flags["episodes"] = args.episodes, "--episodes"
    if args.snapshot_every is not None:  # its range is checked with the config (snapshot_every ≥ 0)
        overrides.setdefault("run", {})["snapshot_every"] = args.snapshot_every
        flags["run.snapshot_every"] = "--snapshot-every"
    config = load_config(args.config, overrides)
    check_overrides_used(config, overrides, flags)
    return config


def parse_sweep(items: list[str]) -> dict[str, list[float]] | None:
    """`["pqn.lr=1e-4,3e-4"]` → {"pqn.lr": [1e-4, 3e-4]} (None: no sweep); the fields are checked by the host loop."""
    sweep: dict[str, list[float]] = {}
    for item in items:
        field, sep, text = item.partition("=")
        try:
            values = [float(v) for v in text.split(",")]
        except ValueError:
            values = []
        if not sep or not field.strip() or not values:
            raise ValueError(f"--sweep takes key.path=v1,v2,… with numbers (e.g. pqn.lr=1e-4,3e-4), got {item!r}")
        if field.strip() in sweep:
            raise ValueError(f"--sweep {field.strip()} is given twice")
        sweep[field.strip()] = values
    return sweep or None


def train(argv: list[str] | None = None, prog: str = "lfjax train") -> int:
    args = train_parser(prog).parse_args(argv)
    from lfjax.provenance import command_line

    try:
        from lfjax.distributed import initialize

        initialize()  # one process of several (lfjax launch, srun), before anything touches a device
        compile_cache()
        config = resolve_train_config(args)
        if args.print_config:
            import yaml

            from lfjax.run_files import config_record

            print(yaml.safe_dump(config_record(config), sort_keys=False), end="")
            return 0
        from lfjax.experiment import TrainingDiverged, parse_seeds, run_experiment

        seeds, sweep = parse_seeds(args.seed), parse_sweep(args.sweep)
        if args.eval_episodes < 0:
            raise ValueError(f"--eval-episodes must be an int in [0, inf), got {args.eval_episodes}")
        out = Path(args.out) if args.out else runs_dir() / config.run.name
        result = run_experiment(config, seeds, out, resume=args.resume, progress=not args.no_progress,
                                command=command_line(_prog_command(prog), argv), tensorboard=args.tensorboard,
                                sweep=sweep)
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except TrainingDiverged as err:
        print(f"error: {err}", file=sys.stderr)
        return 3
    from lfjax.distributed import is_primary

    if not is_primary():  # of several processes, process 0 reports (and scores the policies) for the run
        return 0
    if result.status == "interrupted":
        print(f"interrupted after chunk {result.chunks}; checkpoint saved. Continue with --resume --out {out}")
        return 0
    print(f"finished: {result.chunks} chunks in {out}")
    from lfjax.run_files import members

    report(out, [m.folder for m in members(seeds, sweep)], args.eval_episodes, progress=not args.no_progress)
    return 0


def _member_label(folder: str) -> str:
    return f"seed {folder.removeprefix('seed')}" if "/" not in folder else folder


def _validated(v: dict | None) -> str:
    """What the saved policy is, for a run validated inside training (`lfjax.validator`): empty otherwise."""
    if not v:
        return ""
    best = v["best"]
    rates = " / ".join(f"{100 * x:.1f}%" for x in best["success"].values())
    solved = f", validated solved at {v['solved']['wall_s']} s" if v["solved"] else ", never validated solved"
    return f"  (the best validation: chunk {best['chunk']}, Hard / fresh {rates}{solved})"


def _prog_command(prog: str) -> str:
    return "python scripts/run.py" if prog.endswith("run.py") else (
        "python scripts/evaluate.py" if prog.endswith("evaluate.py") else prog)


def report(out: Path, folders: list[str], episodes: int, progress: bool = True) -> None:
    """Each member's (seed's) final training success and policy file; with `episodes`, its greedy success on Hard
    and fresh geometries (the evaluation key, written to <out>/eval_final.json); the command that evaluates more."""
    results = {}
    if episodes:
        import jax

        import lfjax
        from lfjax.evaluation.evaluator import EVAL_KEY
        from lfjax.provenance import stamp

        key = jax.random.PRNGKey(EVAL_KEY)
        for f in folders:
            policy = lfjax.load_policy(out / f)
            for g in EVAL_GEOMETRIES:
                if progress:
                    print(f"evaluating {_member_label(f)} on {g} ({episodes} greedy episodes) …", flush=True)
                results.setdefault(f, {})[g] = lfjax.evaluate(policy, g, num_episodes=episodes, key=key)
        meta = json.loads((out / "run.json").read_text())
        (out / "eval_final.json").write_text(json.dumps(
            {**stamp(f"{meta.get('command') or 'lfjax train'} (its end-of-run evaluation)"), "episodes": episodes,
             "key": EVAL_KEY, "results": results}, indent=1) + "\n")
    geoms = EVAL_GEOMETRIES if results else ()
    width = max([6, *(len(f) + 1 for f in folders if "/" in f)])
    print(f"{'seed':<{width}} {'training success':>16}" + "".join(f" {g + ' (greedy)':>24}" for g in geoms))
    for f in folders:
        summary = json.loads((out / f / "summary.json").read_text())
        row = f"{f.removeprefix('seed') if '/' not in f else f:<{width}} {100 * summary['success_window']:>15.1f}%"
        for g in geoms:
            m = results[f][g]
            lo, hi = m["success_ci95"]
            row += f" {100 * m['success_rate']:>9.1f}% [{100 * lo:.1f}, {100 * hi:.1f}]"
        print(row + f"   {out / f / 'policy.msgpack'}" + _validated(summary.get("validation")))
    if results:
        print(f"(training success: the last ε-greedy training episodes; greedy: {episodes} episodes per seed and "
              f"geometry, 95% Wilson intervals, written to {out / 'eval_final.json'})")
    print(f"evaluate further: lfjax evaluate --policy {out} --geometry all --episodes 500")
    print(f"plot the run:     python scripts/plot_run.py {out}")


# ----------------------------------------------------------------------------------------------------------
# evaluate


def evaluate_parser(prog: str = "lfjax evaluate") -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog=prog, description="Evaluate trained policies or a baseline controller greedily; "
                                 "print a table and write JSON.")
    ap.add_argument("--policy", "--run", dest="policy", required=False,
                    help="a run folder (each seed<k>/ in it), a seed folder, a policy .msgpack, or "
                         f"a controller: {' | '.join(CONTROLLERS)}")
    ap.add_argument("--controller", default=None, help=argparse.SUPPRESS)  # the older spelling of --policy NAME
    ap.add_argument("--seed", default=None, help="only these seeds of a run folder ('0..4', '0,2', '3')")
    ap.add_argument("--geometry", default="hard", help=f"{' | '.join(GEOMETRIES)} | all")
    ap.add_argument("--episodes", type=int, default=500)
    ap.add_argument("--key", type=int, default=None, help="evaluation PRNG key (default: lfjax.evaluation.EVAL_KEY)")
    ap.add_argument("--dynamics", default=None, help=f"robot dynamics for every robot: {' | '.join(DYNAMICS)} "
                                                     "(default: none, exact (v, ω); docs/world.md §18)")
    ap.add_argument("--out", default=None, help="JSON output (default: <run>/eval_<geometry>.json, or "
                                                "$LFJAX_RUNS/eval_<controller>_<geometry>.json)")
    return ap


def load_policies(source: str, seeds: str | None = None) -> dict:
    """name → Policy for `source`: a controller name, a policy file, a seed folder or a run folder (its seeds)."""
    import lfjax
    from lfjax.baselines import APFController, RandomPolicy, WaypointController
    from lfjax.experiment import parse_seeds

    make = {"waypoint": WaypointController, "apf": APFController, "random": RandomPolicy}
    if source in make:
        return {source: make[source]()}
    path = Path(source)
    if path.is_file() or (path / "policy.msgpack").is_file():
        return {path.stem if path.is_file() else path.name: lfjax.load_policy(path)}
    if not path.is_dir():
        raise ValueError(f"--policy {source!r} is neither a folder, a policy file nor a controller ({', '.join(make)})")
    found = {p.name: p for p in sorted(path.glob("seed*")) if (p / "policy.msgpack").is_file()}
    if seeds is not None:
        wanted = [f"seed{s}" for s in parse_seeds(seeds)]
        missing = [w for w in wanted if w not in found]
        if missing:
            raise ValueError(f"--seed: {str(path)!r} holds no {', '.join(missing)} (it holds {', '.join(found) or 'none'})")
        found = {w: found[w] for w in wanted}
    if not found:
        raise ValueError(f"--policy {str(path)!r} holds no policy.msgpack, nor seed*/policy.msgpack")
    return {name: lfjax.load_policy(p) for name, p in found.items()}


def evaluate(argv: list[str] | None = None, prog: str = "lfjax evaluate") -> int:
    args = evaluate_parser(prog).parse_args(argv)
    compile_cache()
    try:
        source = args.policy or args.controller
        if source is None or (args.policy and args.controller):
            raise ValueError("give one of --policy PATH|CONTROLLER")
        if args.controller and args.controller not in CONTROLLERS:
            raise ValueError(f"--controller must be one of {sorted(CONTROLLERS)}, got {args.controller!r}")
        geoms = GEOMETRIES if args.geometry == "all" else (args.geometry,)
        if geoms[0] not in GEOMETRIES:
            raise ValueError(f"--geometry must be one of {list(GEOMETRIES) + ['all']}, got {args.geometry!r}")
        if args.episodes < 1:
            raise ValueError(f"--episodes must be an int in [1, inf), got {args.episodes}")
        if args.dynamics is not None and args.dynamics not in DYNAMICS:
            raise ValueError(f"--dynamics must be one of {list(DYNAMICS)}, got {args.dynamics!r}")
        policies = load_policies(source, args.seed)
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2

    import jax

    import lfjax
    from lfjax.evaluation.evaluator import EVAL_KEY
    from lfjax.provenance import command_line, stamp

    key_int = EVAL_KEY if args.key is None else args.key
    key = jax.random.PRNGKey(key_int)
    results = {}
    print(f"{'policy':<12} {'geometry':<15} {'success':>8} {'collision':>9} {'timeout':>8} {'time s':>12} {'final m':>12}")
    for name, policy in policies.items():
        for g in geoms:
            t = time.time()
            m = lfjax.evaluate(policy, g, num_episodes=args.episodes, key=key, dynamics=args.dynamics)
            m["dynamics"] = args.dynamics
            m["eval_wall_s"] = round(time.time() - t, 2)
            results.setdefault(name, {})[g] = m
            ttg = "–" if m["time_to_goal_mean"] is None else f"{m['time_to_goal_mean']:.1f}±{m['time_to_goal_std']:.1f}"
            print(f"{name:<12} {g:<15} {100 * m['success_rate']:>7.1f}% {100 * m['collision_rate']:>8.1f}% "
                  f"{100 * m['timeout_rate']:>7.1f}% {ttg:>12} "
                  f"{m['final_distance_mean']:>6.2f}±{m['final_distance_std']:.2f}")
    if args.out:
        out = Path(args.out)
    elif source in CONTROLLERS:
        out = runs_dir() / f"eval_{source}_{args.geometry}.json"
    else:
        folder = Path(source) if Path(source).is_dir() else Path(source).parent
        out = folder / f"eval_{args.geometry}.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    payload = {**stamp(command_line(_prog_command(prog), argv)), "episodes": args.episodes, "key": key_int,
               "results": results}
    out.write_text(json.dumps(payload, indent=1) + "\n")
    print(f"wrote {out}")
    return 0


def _module_main(module: str, argv: list[str]) -> int:
    import importlib

    return importlib.import_module(module).main(argv)


SUBCOMMANDS = {
    "train": ("train a config for one or more seeds (scripts/run.py)", lambda a: train(a)),
    "evaluate": ("evaluate policies or a controller (scripts/evaluate.py)", lambda a: evaluate(a)),
    "rollout": ("one episode as a GIF and/or an MCAP ROS 2 bag (scripts/rollout.py)",
                lambda a: _module_main("lfjax.rollout", a)),
    "export": ("export a policy for lfjax_runtime and ONNX (scripts/export_policy.py)",
               lambda a: _module_main("lfjax.tools.export_policy", a)),
    "launch": ("run `train` as P local processes joined by jax.distributed (lfjax.distributed)",
               lambda a: _module_main("lfjax.distributed", a)),
    "sweep": ("train configs × seed groups as tasks on Ray, resumable (lfjax.sweep)",
              lambda a: _module_main("lfjax.sweep", a)),
    "figures": ("regenerate Table 2 and the figures from committed policies (scripts/make_figures.py)",
                lambda a: _module_main("lfjax.tools.figures", a)),
}


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    usage = "usage: lfjax {" + ",".join(SUBCOMMANDS) + "} [--help] …\n\n" + "\n".join(
        f"  {name:<9} {text}" for name, (text, _) in SUBCOMMANDS.items()) + "\n\n`lfjax <subcommand> --help` for its flags."
    if not argv or argv[0] in ("-h", "--help"):
        print(usage)
        return 0
    if argv[0] not in SUBCOMMANDS:
        print(f"error: unknown subcommand {argv[0]!r}; one of {', '.join(SUBCOMMANDS)}", file=sys.stderr)
        return 2
    return SUBCOMMANDS[argv[0]][1](argv[1:])


if __name__ == "__main__":
    sys.exit(main())
