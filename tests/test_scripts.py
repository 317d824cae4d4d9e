"""The reproduction scripts run end to end on a tiny trained run."""

import contextlib
import io
import json
import os
import runpy
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from lfjax.analysis import aggregate, snapshot_aggregate
from lfjax.config import load_config
from lfjax.experiment import run_experiment
from lfjax.monitor import read_log

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def tiny_results(tmp_path_factory):
    res = tmp_path_factory.mktemp("results")
    run = res / "runs" / "full"
    run_experiment(load_config(ROOT / "configs" / "smoke.yaml", {"episodes": 12, "snapshot_every": 1}), [0, 1], run,
                   progress=False)
    shutil.rmtree(run / "checkpoints")
    return res


def _script(name: str):
    """scripts/<name>.py imported as a module (the scripts are not a package)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(name, ROOT / "scripts" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _process(*args):
    """`python <args>` as a user runs it, in its own process."""
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, timeout=600, cwd=ROOT)


def _py(script: str, *argv: str) -> subprocess.CompletedProcess:
    """`python <script> <argv>` run in this process as `__main__` (runpy), with the argv, working folder and streams
    a process would have: the imports and compiled programs of earlier calls are reused. The door of each
    script is one `sys.exit(main(...))` line; `_process` runs one of them as a separate process."""
    out, err, argv0, cwd, code = io.StringIO(), io.StringIO(), sys.argv, os.getcwd(), 0
    sys.argv = [script, *argv]
    os.chdir(ROOT)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            runpy.run_path(str(ROOT / script), run_name="__main__")
    except SystemExit as e:
        code = e.code if isinstance(e.code, int) else int(e.code is not None)
    finally:
        sys.argv = argv0
        os.chdir(cwd)
    return subprocess.CompletedProcess([script, *argv], code, out.getvalue(), err.getvalue())


def test_evaluate_script_on_a_run(tiny_results):
    out = tiny_results / "eval.json"
    r = _process("scripts/evaluate.py", "--run", str(tiny_results / "runs" / "full"), "--geometry", "hard",
            "--episodes", "4", "--out", str(out))
    assert r.returncode == 0, r.stderr[-2000:]
    data = json.loads(out.read_text())
    assert set(data["results"]) == {"seed0", "seed1"} and data["results"]["seed0"]["hard"]["num_episodes"] == 4
    bad = _py("scripts/evaluate.py", "--controller", "oracle")
    assert bad.returncode == 2 and "--controller" in bad.stderr


def test_robustness_script_writes_a_grid_and_a_figure(tiny_results, tmp_path):
    out, fig = tmp_path / "rob.json", tmp_path / "rob.png"
    r = _py("scripts/robustness.py", "--run", f"tiny={tiny_results / 'runs' / 'full'}", "--quick", "--episodes", "4",
            "--out", str(out), "--figure", str(fig))
    assert r.returncode == 0, r.stderr[-2000:]
    res = json.loads(out.read_text())["results"]["tiny"]
    assert res["seeds"] == ["seed0", "seed1"] and res["latency"]["levels"] == [0.0, 2]
    assert len(res["lidar_noise"]["hard"]) == 2 and len(res["lidar_noise"]["hard"][0]) == 2 and fig.stat().st_size > 0
    bad = _py("scripts/robustness.py", "--run", "nolabel")
    assert bad.returncode == 2 and "LABEL=DIR" in bad.stderr


@pytest.mark.filterwarnings("ignore:No artists with labels")  # the tiny run's plots have no legend
def test_make_figures_regenerates_tables_and_figures(tiny_results):
    # a hand-made snapshot score (scripts/score_snapshots.py's format) is reported beside the final policies
    snap = lambda h, g: {"episodes": 10, "hard": h, "generalization": g}  # noqa: E731
    seeds = {"seed0": {"snapshots": [snap(1.0, 0.5), snap(0.0, 0.5)], "hard_mean": 0.5, "generalization_mean": 0.5},
             "seed1": {"snapshots": [snap(1.0, 0.0)], "hard_mean": 1.0, "generalization_mean": 0.0}}
    (tiny_results / "runs" / "full" / "snapshots_eval.json").write_text(
        json.dumps({"seeds": seeds, "last_episodes": 10, "episodes": 4}))
    platoon = tiny_results / "runs" / "platoon_leader"  # another task: left to results/platoon/
    (platoon / "seed0").mkdir(parents=True)
    shutil.copy(tiny_results / "runs" / "full" / "seed0" / "policy.msgpack", platoon / "seed0")
    (platoon / "config.yaml").write_text("env:\n  num_followers: 3\n")
    r = _py("scripts/make_figures.py", "--episodes", "4", "--results", str(tiny_results))
    assert r.returncode == 0, r.stderr[-2000:]
    table = json.loads((tiny_results / "table2.json").read_text())
    agg = table["variants"]["full"]["aggregate"]
    assert agg["hard"]["seeds"] == 2 and agg["hard"]["episodes_per_seed"] == 4
    assert set(table["controllers"]) == {"waypoint", "apf", "random"} and set(table["variants"]) == {"full"}
    assert table["controllers"]["waypoint"]["hard"]["success_rate"] == 1.0
    md = (tiny_results / "table2.md").read_text()
    assert "| full | 2 |" in md
    assert table["variants"]["full"]["snapshots"]["hard"]["success_rate"] == 0.75
    assert "## Final policies against their last snapshots" in md and "| full | 2 | last 10 (1–2) |" in md
    # a row whose first seeds were trained without snapshots compares them with the same seeds' final policies
    per_seed = table["variants"]["full"]["per_seed"]
    # seed0 differs from seed1, so the over-every-seed final could not pass for seed1's alone
    per_seed["seed0"]["hard"]["success_rate"] = 0.123
    table["variants"]["full"]["aggregate"] = aggregate(per_seed)
    table["variants"]["full"]["snapshots"] = snapshot_aggregate(
        {"seeds": {"seed1": seeds["seed1"]}, "last_episodes": 10, "episodes": 4}, per_seed)
    from lfjax.tools import table2

    seed1_final = table2._pct(per_seed["seed1"]["hard"]["success_rate"])
    assert f"| full | 1 of 2 | last 10 (1) | {seed1_final} [" in table2.render_markdown(table)
    assert (tiny_results / "figures" / "fig3_success.png").is_file()
    assert (tiny_results / "figures" / "learning_curves.png").is_file()
    assert (tiny_results / "figures" / "q_values.png").is_file()
    for e in table["per_plateau_episodes"]["full"].values():  # a plateau says where it started and ended
        assert e is None or set(e) == {"episode", "start_return", "plateau_return"}
    assert set(table["per_episodes_to_80pct_success"]["full"]) == {"seed0", "seed1"}
    assert set(table["training_phases"]["full"]) == {"seed0", "seed1"}


def test_phase_summary_reads_each_phase_of_a_log():
    from lfjax.tools import figures as mf

    log = [{"phase": 1, "episodes": 100, "success_window": 0.1, "q_mean": 5.0, "updated": 0},  # warm-up: no Q
           {"phase": 1, "episodes": 200, "success_window": 0.3, "q_mean": 50.0, "updated": 10},
           {"phase": 1, "episodes": 300, "success_window": 0.2, "q_mean": 70.0, "updated": 10},
           {"phase": 2, "episodes": 400, "success_window": 0.9, "q_mean": 90.0, "updated": 10},
           {"phase": 2, "episodes": 500, "success_window": 0.6, "q_mean": 80.0, "updated": 10}]
    s = mf.phase_summary(log)
    assert s["phases"]["1"] == {"best_success_window": 0.3, "best_at_episode": 200, "median_q": 60.0,
                                "episodes": [100, 300]}
    assert s["phases"]["2"]["best_at_episode"] == 400 and s["phases"]["2"]["median_q"] == 85.0
    assert "3" not in s["phases"] and s["final_success_window"] == 0.6 and s["first_80pct_episode"] == 400


def test_snapshots_and_validation_selection(tiny_results, tmp_path):
    import jax
    import numpy as np

    import lfjax
    from lfjax.evaluation.evaluator import VALIDATION_KEY

    run, out = tmp_path / "run", tmp_path / "selected"
    shutil.copytree(tiny_results / "runs" / "full", run)  # the scripts below write into the run
    snaps = sorted((run / "seed0" / "snapshots").glob("ep*.msgpack"))
    live = [row["live_steps"] > 0 for row in read_log(run / "seed0")]
    assert len(snaps) == sum(live) >= 2  # one per chunk while the seed trains
    # the last snapshot is the exported final policy
    final, last = lfjax.load_policy(run / "seed0"), lfjax.load_policy(snaps[-1])
    assert all(np.array_equal(a, b) for a, b in zip(jax.tree.leaves(final.params), jax.tree.leaves(last.params)))

    r = _py("scripts/select_policy.py", "--run", str(run), "--out", str(out), "--episodes", "4")
    assert r.returncode == 0, r.stderr[-2000:]
    sel = json.loads((out / "seed0" / "selection.json").read_text())
    assert len(sel["validation"]) == len(snaps) + 1 and sel["validation_key"] == VALIDATION_KEY
    assert sel["command"].startswith("python scripts/select_policy.py") and sel["git_commit"] and sel["cpu"]
    src = run / "seed0" / ("snapshots/" + sel["selected"] if sel["selected"].startswith("ep") else sel["selected"])
    assert (out / "seed0" / "policy.msgpack").read_bytes() == src.read_bytes()
    best = max((v["hard"] + v["generalization"]) / 2 for v in sel["validation"].values())
    assert sel["score"] == pytest.approx(best)
    # the vmapped, params-as-argument validation rollout agrees with the standard evaluator
    for name in (snaps[0].name, "policy.msgpack"):
        f = run / "seed0" / ("snapshots/" + name if name.startswith("ep") else name)
        m = lfjax.evaluate(lfjax.load_policy(f), "hard", num_episodes=4, key=jax.random.PRNGKey(VALIDATION_KEY))
        assert sel["validation"][name]["hard"] == pytest.approx(m["success_rate"])
        assert sel["validation"][name]["hard_return"] == pytest.approx(m["return_mean"], rel=1e-5)

    # scoring a row over its last snapshots: only those in the last N episodes, the test key
    eps = [int(p.stem[2:]) for p in snaps]
    last = eps[-1] - eps[-2]  # the window holds the last two snapshots
    r = _py("scripts/score_snapshots.py", "--run", str(run), "--last-episodes", str(last), "--episodes", "4")
    assert r.returncode == 0, r.stderr[-2000:]
    scored = json.loads((run / "snapshots_eval.json").read_text())
    assert [s["episodes"] for s in scored["seeds"]["seed0"]["snapshots"]] == eps[-2:]
    m = lfjax.evaluate(lfjax.load_policy(snaps[-1]), "hard", num_episodes=4)
    assert scored["seeds"]["seed0"]["snapshots"][-1]["hard"] == m["success_rate"]
    h = [s["hard"] for s in scored["seeds"]["seed0"]["snapshots"]]
    assert scored["row"]["hard_mean"] == pytest.approx(sum(h) / 2)


def test_score_snapshots_finds_each_legs_snapshots(tmp_path):
    ss = _script("score_snapshots")
    for leg, seed in (("legA", "seed0"), ("legB", "seed1"), ("legB", "seed0")):
        (tmp_path / leg / seed / "snapshots").mkdir(parents=True)
    roots = [tmp_path / "legA", tmp_path / "legB"]
    assert ss.snapshot_dir("seed0", roots) == tmp_path / "legA" / "seed0" / "snapshots"  # the first root wins
    assert ss.snapshot_dir("seed1", roots) == tmp_path / "legB" / "seed1" / "snapshots"
    with pytest.raises(ValueError, match="no seed2/snapshots/"):
        ss.snapshot_dir("seed2", roots)


def test_score_snapshots_scores_the_seeds_asked_for(tmp_path):
    ss = _script("score_snapshots")
    for k in range(5):
        (tmp_path / f"seed{k}").mkdir()
        (tmp_path / f"seed{k}" / "log.jsonl").write_text("{}\n")
    assert [p.name for p in ss.pick_seeds(tmp_path, None)] == [f"seed{k}" for k in range(5)]
    assert [p.name for p in ss.pick_seeds(tmp_path, "3..4")] == ["seed3", "seed4"]
    with pytest.raises(ValueError, match=r"--seed '4..5': seed5 not in --policy"):
        ss.pick_seeds(tmp_path, "4..5")
    with pytest.raises(ValueError, match="--seed must look like"):
        ss.pick_seeds(tmp_path, "three")


def test_headline_seeds_scores_a_row_against_another(tiny_results, tmp_path):
    run = tiny_results / "runs" / "full"
    out, table = tmp_path / "h.json", tmp_path / "h.md"
    r = _py("scripts/headline_seeds.py", "--run", str(run), "--seed", "0..1", "--versus", str(run), "--episodes", "3",
            "--key", "eval", "--out", str(out), "--table", str(table))
    assert r.returncode == 0, r.stderr[-3000:]
    data = json.loads(out.read_text())
    assert data["command"].startswith("python scripts/headline_seeds.py") and data["git_commit"] and data["cpu"]
    assert set(data["row"]["per_seed"]) == {"seed0", "seed1"} and data["row"]["summary"]["seeds"] == 2
    assert data["probability_of_improvement"] == 0.5  # a row against itself
    assert "Probability of improvement" in table.read_text()
    bad = _py("scripts/headline_seeds.py", "--run", str(run), "--seed", "0..5", "--versus", str(run), "--out", str(out))
    assert bad.returncode == 2 and "no policy for seeds [2, 3, 4, 5]" in bad.stderr


def test_platoon_eval_on_a_tiny_grid(tiny_results, tmp_path):
    out = tmp_path / "grid.json"
    run = tiny_results / "runs" / "full"  # two policies of one architecture: one compiled rollout per mode
    r = _py("scripts/platoon_eval.py", "--policy", str(run / "seed1"), "--policy", str(run / "seed0"), "--geometry", "hard",
            "generalization", "--followers", "3", "--packet-loss", "0", "0.3", "--topology", "predecessor",
            "--success-mode", "leader", "platoon", "--episodes", "3", "--out", str(out))
    assert r.returncode == 0, r.stderr[-3000:]
    data = json.loads(out.read_text())
    assert data["command"].startswith("python scripts/platoon_eval.py") and "git_commit" in data
    rows = data["rows"]
    assert len(rows) == 2 * 2 * 2 * 2  # policies × geometries × losses × modes (one N: each N is a compile)
    assert {r["policy"] for r in rows} == {"full/seed1", "full/seed0"}
    for row in rows:
        assert len(row["spacing_rmse"]) == len(row["follower_collision_rate"]) == row["num_followers"]
    bad = _py("scripts/platoon_eval.py", "--policy", "oracle", "--out", str(out))
    assert bad.returncode == 2 and "oracle" in bad.stderr
    md, png = tmp_path / "t.md", tmp_path / "f.png"
    r = _py("scripts/platoon_eval.py", "render", str(out), "--table", str(md), "--figure", str(png))
    assert r.returncode == 0, r.stderr[-3000:]
    lines = md.read_text().splitlines()
    assert len(lines) == 2 + 2 and png.stat().st_size > 0  # header + rule, policies × N (one topology)
    half = tmp_path / "half.json"  # two grid files render as one: each holds one policy's rows
    half.write_text(json.dumps({"rows": [r for r in rows if r["policy"] == "full/seed0"]}))
    out.write_text(json.dumps({"rows": [r for r in rows if r["policy"] == "full/seed1"]}))
    r = _py("scripts/platoon_eval.py", "render", str(out), str(half), "--table", str(md), "--figure", str(png))
    assert r.returncode == 0 and md.read_text().splitlines() == lines, r.stderr[-3000:]
    w3 = next(ln for ln in lines if ln.startswith("| full/seed1 | predecessor | 3 |"))
    cell = {(r["success_mode"], r["packet_loss"]): r for r in rows
            if r["policy"] == "full/seed1" and r["num_followers"] == 3 and r["geometry"] == "hard"}
    assert f"{100 * cell[('leader', 0.3)]['success_rate']:.0f} / {100 * cell[('platoon', 0.3)]['success_rate']:.0f}" in w3


def test_time_to_solve_first_held_and_share():
    tts = _script("time_to_solve")
    pts = [{"wall_s": float(i), "env_steps": 10 * i, "episodes": i, "hard": h, "generalization": g}
           for i, (h, g) in enumerate([(0.5, 0.5), (1.0, 0.99), (1.0, 0.9), (0.99, 1.0), (1.0, 1.0)])]
    first = tts.first_solved(pts, 0.99)
    assert first == {"wall_s": 1.0, "env_steps": 10, "episodes": 1}
    assert tts.held_from(pts, 0.99)["episodes"] == 3  # solved at 1, lost at 2, solved for good from 3
    assert tts.share_solved_after(pts, 0.99, first) == 2 / 3
    assert tts.held_from(pts[:3], 0.99) is None and tts.share_solved_after(pts, 0.99, None) is None


def test_pooling_seeds_averages_each_cell_over_a_variants_seeds():
    pe = _script("platoon_eval")
    cell = {"geometry": "hard", "num_followers": 3, "packet_loss": 0.0, "topology": "leader", "success_mode": "platoon"}
    rows = [{**cell, "policy": "pqn/seed0", "success_rate": 1.0, "string_gain_max": 0.9},
            {**cell, "policy": "pqn/seed1", "success_rate": 0.5, "string_gain_max": 1.1},
            {**cell, "num_followers": 6, "policy": "pqn/seed0", "success_rate": 0.25, "string_gain_max": None},
            {**cell, "policy": "waypoint", "success_rate": 1.0, "string_gain_max": 0.95}]
    pooled = {(r["policy"], r["num_followers"]): r for r in pe.pool_seeds(rows)}
    assert set(pooled) == {("pqn (2 seeds)", 3), ("pqn (1 seed)", 6), ("waypoint", 3)}
    assert pooled[("pqn (2 seeds)", 3)]["success_rate"] == 0.75
    assert pooled[("pqn (2 seeds)", 3)]["string_gain_max"] == pytest.approx(1.0)
    assert pooled[("pqn (1 seed)", 6)]["string_gain_max"] is None and pooled[("waypoint", 3)] is rows[3]


def test_string_stability_script_writes_its_rows_and_refuses_a_bad_platoon(tmp_path):
    out, png = tmp_path / "ss.json", tmp_path / "ss.png"
    r = _py("scripts/string_stability.py", "--followers", "3", "--law", "pd", "cacc", "--topology", "leader",
            "--channel", "0", "0.3:5", "--frequencies", "2", "--lowest", "0.3", "--highest", "1.0", "--warmup-s", "20",
            "--periods", "1", "--out", str(out), "--figure", str(png), "--table", str(tmp_path / "ss.md"))
    assert r.returncode == 0, r.stderr[-3000:]
    data = json.loads(out.read_text())
    assert data["command"].startswith("python scripts/string_stability.py") and data["git_commit"] and data["cpu"]
    assert [(x["follower_law"], x["packet_loss"], x["burst_length"]) for x in data["rows"]] == [
        ("pd", 0.0, 0.0), ("pd", 0.3, 5.0), ("cacc", 0.0, 0.0), ("cacc", 0.3, 5.0)]
    assert all(np.asarray(x["gain"]).shape == (2, 2) for x in data["rows"]) and png.stat().st_size > 0
    lines = (tmp_path / "ss.md").read_text().splitlines()
    assert len(lines) == 2 + 2 and lines[2].startswith(f"| pd | leader | {data['rows'][0]['gain_inf']:.2f} (link ")
    bad = _py("scripts/string_stability.py", "--followers", "9", "--out", str(out))
    assert bad.returncode == 2 and "--followers must be in [1, 8]" in bad.stderr


def test_rollout_draws_a_trained_leader_in_its_own_world(tiny_results, tmp_path):
    gif = tmp_path / "r.gif"
    r = _py("scripts/rollout.py", "--policy", str(tiny_results / "runs" / "full" / "seed0"), "--followers", "2",
            "--topology", "leader", "--follower-law", "cacc", "--every", "100", "--out", str(gif))
    assert r.returncode == 0, r.stderr[-3000:]
    assert gif.stat().st_size > 0 and "full/seed0, hard, 2 followers (leader, cacc)" in r.stdout + r.stderr
    waypoint = _py("scripts/rollout.py", "--followers", "2", "--topology", "leader", "--follower-law", "cacc", "--every",
                   "100", "--out", str(tmp_path / "w.gif"))
    outcome = [next(ln for ln in x.stdout.splitlines() if ln.startswith("outcome:")) for x in (r, waypoint)]
    assert outcome[0] != outcome[1]  # the trained leader drove, not the waypoint controller


def test_platoon_eval_renders_the_law_table(tiny_results, tmp_path):
    out, md, png = tmp_path / "grid.json", tmp_path / "t.md", tmp_path / "f.png"
    run = tiny_results / "runs" / "full"
    r = _py("scripts/platoon_eval.py", "--policy", str(run / "seed1"), "--policy", str(run / "seed0"), "--geometry", "hard",
            "--followers", "2", "--packet-loss", "0.3", "--burst-length", "0", "5", "--topology", "leader",
            "--success-mode", "platoon", "--follower-law", "pd", "cacc", "--episodes", "3", "--out", str(out))
    assert r.returncode == 0, r.stderr[-3000:]
    rows = json.loads(out.read_text())["rows"]
    r = _py("scripts/platoon_eval.py", "render", str(out), "--by-law", "--table", str(md), "--figure", str(png))
    assert r.returncode == 0, r.stderr[-3000:]
    lines = md.read_text().splitlines()
    assert len(lines) == 2 + 2 and png.stat().st_size > 0  # header + rule, one leader (2 seeds) × 2 laws
    cacc = [x for x in rows if x["follower_law"] == "cacc" and x["burst_length"] == 5.0]
    mean = 100 * sum(x["success_rate"] for x in cacc) / 2
    assert lines[3].startswith("| full (2) | cacc | 2 | ") and f" | {mean:.1f} | " in lines[3]
    two = [{**rows[0], "policy": f"v/seed{k}", "success_rate": x, "collision_robots_rate": x / 2}
           for k, x in enumerate((0.2, 0.6))]
    pooled = _script("platoon_eval").law_table(two).splitlines()[2]  # the seeds' mean, not either seed
    assert pooled.startswith("| v (2) | ") and " | 40.0 | 20.0 | " in pooled
