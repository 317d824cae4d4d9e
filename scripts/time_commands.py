#!/usr/bin/env python
"""Time the README's commands as a new user runs them, and keep each timing with its CPU and commit:
the install into a fresh venv, the test suite, `--print-config`, one evaluation. Prints and merges into a JSON file.

    python scripts/time_commands.py install tests print-config evaluate --out results/command_times.json

`install` makes a new venv in a temporary folder and runs the README's install command there
(`pip install -c constraints.txt -e ".[dev]"`, wheels from the machine's package index or cache);
`tests` runs the README's test command (`python -m pytest -q`, with `--durations=30` for the report of the
slowest 30, which adds no work) in this checkout, from a cold JAX compile cache unless `--warm-cache`, and sums
every process's XLA compiles (`tests/support/compile_log`: where the suite's time goes); the first row it replaced
stays as `tests_before`, the baseline (delete it to start a new one).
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


def time_tests(warm: bool) -> dict:
    sys.path.insert(0, str(ROOT / "tests" / "support"))
    from compile_profile import summary

    env = dict(os.environ)
    with tempfile.TemporaryDirectory(prefix="lfjax_jax_cache_") as d:
        if not warm:
            env["JAX_COMPILATION_CACHE_DIR"] = d  # a cold cache, as on a fresh clone
        log = Path(d) / "compiles.jsonl"  # every process's compile stages (tests/support/compile_log)
        env["LFJAX_COMPILE_LOG"] = str(log)
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT / "tests" / "support" / "compile_log"),
                                                          env.get("PYTHONPATH")]))
        wall, rc, out = _timed(TESTS + " --durations=30", env, keep=200_000)
        compiles = summary(log)
    return {"command": TESTS, "wall_s": round(wall, 1), "minutes": round(wall / 60, 1), "returncode": rc,
            "jax_cache": "warm" if warm else "cold", "summary": out.strip().splitlines()[-1] if out.strip() else "",
            "failed": [ln for ln in out.splitlines() if ln.startswith(("FAILED", "ERROR"))],
            "slowest": [{"s": float(t), "phase": ph, "test": name} for t, ph, name in SLOWEST.findall(out)],
            "compiles": compiles}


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
    ap.add_argument("--warm-cache", action="store_true", help="tests: keep the usual JAX compile cache")
    ap.add_argument("--out", default=str(ROOT / "results" / "command_times.json"))
    args = ap.parse_args(argv)
    from lfjax.provenance import command_line, stamp

    out = Path(args.out)
    data = json.loads(out.read_text()) if out.is_file() else {"timings": {}}
    for what in args.what:
        row = {"install": time_install, "tests": lambda: time_tests(args.warm_cache),
               "print-config": time_print_config, "evaluate": time_evaluate}[what]()
        row = {"timed_command": row.pop("command"), **row}
        row.update(stamp(command_line("python scripts/time_commands.py", argv)), date=time.strftime("%Y-%m-%d %H:%M"))
        if what == "tests" and "tests" in data["timings"]:  # the baseline a speed-up is measured against
            data["timings"].setdefault("tests_before", data["timings"]["tests"])
        data["timings"][what] = row
        print(f"{what}: {row['wall_s']} s (rc {row['returncode']})")
    data.update(stamp(command_line("python scripts/time_commands.py", argv)))
    data["what"] = "wall-clock seconds of the README's commands on this machine, each with its own command, commit and CPU"
    out.write_text(json.dumps(data, indent=1) + "\n")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
