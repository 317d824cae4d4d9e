#!/usr/bin/env python
"""Time the README's commands as a new user runs them, and keep each timing with its CPU and commit:
the install into a fresh venv, the test suite, `--print-config`, one evaluation. Prints and merges into a JSON file.

    python scripts/time_commands.py install tests print-config evaluate --out results/command_times.json

`install` makes a new venv in a temporary folder and runs the README's install command there
(`pip install -c constraints.txt -e ".[dev]"`, wheels from the machine's package index or cache);
`tests` runs the README's test command (`python -m pytest -q`, with `--durations=30` for the report of the
slowest 30, which adds no work) in this checkout, from a cold JAX compile cache, and sums every process's XLA
compiles (`tests/support/compile_log`: where the suite's time goes); the first row it replaced stays as
`tests_before`, the baseline (delete it to start a new one). With `--warm`, the suite runs a second time on the
cache the first run filled, as the row `tests_warm`: the suite's time without its compiles, a floor for the cold run.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
INSTALL = 'pip install -q -c constraints.txt -e ".[dev]"'
TESTS = "python -m pytest -q"
PRINT_CONFIG = "python scripts/run.py --config pqn --set pqn.total_env_steps=200000 --print-config"
EVALUATE = "python scripts/evaluate.py --policy results/runs/pqn/seed0 --geometry all --episodes 500 --out {out}"


def _timed(cmd: str, env: dict | None = None, keep: int = 4000) -> tuple[float, int, str]:
    t = time.perf_counter()
    res = subprocess.run(["bash", "-c", cmd], cwd=ROOT, env=env, capture_output=True, text=True)
    return time.perf_counter() - t, res.returncode, (res.stdout + res.stderr)[-keep:]


SLOWEST = re.compile(r"^([0-9.]+)s (setup|call|teardown)\s+(\S+)$", re.M)  # a line of pytest's --durations report


def time_install() -> dict:
    with tempfile.TemporaryDirectory(prefix="lfjax_install_") as d:
        venv = Path(d) / "venv"
        wall, rc, tail = _timed(f"{sys.executable} -m venv {venv} && . {venv}/bin/activate && {INSTALL}")
    return {"command": INSTALL + " (in a fresh venv, after python3 -m venv)", "wall_s": round(wall, 1), "returncode": rc,
            "output_tail": tail if rc else ""}


def _suite(env: dict, log: Path, cache: str) -> dict:
    """One timed run of the README's test command under `env`, its compile log summed."""
    from compile_profile import summary  # tests/support, on sys.path from time_tests

    env = env | {"LFJAX_COMPILE_LOG": str(log)}  # every process's compile stages (tests/support/compile_log)
    wall, rc, out = _timed(TESTS + " --durations=30", env, keep=200_000)
    return {"command": TESTS, "wall_s": round(wall, 1), "minutes": round(wall / 60, 1), "returncode": rc,
            "jax_cache": cache, "summary": out.strip().splitlines()[-1] if out.strip() else "",
            "failed": [ln for ln in out.splitlines() if ln.startswith(("FAILED", "ERROR"))],
            "slowest": [{"s": float(t), "phase": ph, "test": name} for t, ph, name in SLOWEST.findall(out)],
            "compiles": summary(log)}


def time_tests(warm: bool) -> dict[str, dict]:
    """{"tests": the suite from a cold compile cache} and, if `warm`, "tests_warm": again on the cache it filled."""
    sys.path.insert(0, str(ROOT / "tests" / "support"))
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT / "tests" / "support" / "compile_log"),
                                                      env.get("PYTHONPATH")]))
    with tempfile.TemporaryDirectory(prefix="lfjax_jax_cache_") as d:
        env["JAX_COMPILATION_CACHE_DIR"] = str(Path(d) / "cache")  # a cold cache, as on a fresh clone
        rows = {"tests": _suite(env, Path(d) / "cold.jsonl", "cold")}
        if warm:
            rows["tests_warm"] = _suite(env, Path(d) / "warm.jsonl", "warm: filled by the cold run just before")
    return rows


def time_print_config() -> dict:
    wall, rc, _ = _timed(PRINT_CONFIG)
    return {"command": PRINT_CONFIG, "wall_s": round(wall, 2), "returncode": rc}


def time_evaluate() -> dict:
    with tempfile.TemporaryDirectory(prefix="lfjax_eval_") as d:
        wall, rc, _ = _timed(EVALUATE.format(out=Path(d) / "eval.json"))
    return {"command": EVALUATE.format(out="FILE"), "wall_s": round(wall, 1), "returncode": rc}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("what", nargs="+", choices=("install", "tests", "print-config", "evaluate"))
    ap.add_argument("--warm", action="store_true",
                    help="tests: then run the suite again on the compile cache the cold run filled (row tests_warm)")
    ap.add_argument("--out", default=str(ROOT / "results" / "command_times.json"))
    args = ap.parse_args(argv)
    from lfjax.provenance import command_line, stamp

    out = Path(args.out)
    data = json.loads(out.read_text()) if out.is_file() else {"timings": {}}
    for what in args.what:
        rows = {"install": lambda: {"install": time_install()}, "tests": lambda: time_tests(args.warm),
                "print-config": lambda: {"print-config": time_print_config()},
                "evaluate": lambda: {"evaluate": time_evaluate()}}[what]()
        for name, row in rows.items():
            row = {"timed_command": row.pop("command"), **row}
            row.update(stamp(command_line("python scripts/time_commands.py", argv)),
                       date=time.strftime("%Y-%m-%d %H:%M"))
            if name == "tests" and "tests" in data["timings"]:  # the baseline a speed-up is measured against
                data["timings"].setdefault("tests_before", data["timings"]["tests"])
            data["timings"][name] = row
            print(f"{name}: {row['wall_s']} s (rc {row['returncode']})", flush=True)
        if what == "tests" and not args.warm:  # a warm row belongs with the cold run before it, not a newer one
            data["timings"].pop("tests_warm", None)
    data.update(stamp(command_line("python scripts/time_commands.py", argv)))
    data["what"] = "wall-clock seconds of the README's commands on this machine, each with its own command, commit and CPU"
    out.write_text(json.dumps(data, indent=1) + "\n")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
