"""The recipe search's reading of its runs (lfjax/recipe_search.py): solved seeds, env steps to solved, seconds."""

import json

from lfjax import recipe_search as rs


def _run(tmp_path, solved_at: dict):
    run = tmp_path / "cand"
    (run).mkdir()
    (run / "run.json").write_text(json.dumps({"seeds": sorted(solved_at), "config": {},
                                              "command": "python scripts/run.py --config pqn --set pqn.epochs=1 "
                                                         "--set run.validate_every=1 --out x"}))
    for s, steps in solved_at.items():
        (run / f"seed{s}").mkdir()
        v = {"solved": None if steps is None else {"env_steps": steps, "chunk": 1},
             "best": {"success": {"hard": 1.0 if steps else 0.5, "generalization": 0.97}}}
        (run / f"seed{s}" / "summary.json").write_text(json.dumps({"validation": v}))
    return run


def test_candidate_row_counts_solved_seeds_and_their_env_steps(tmp_path):
    row = rs.candidate_row(_run(tmp_path, {0: 1_000_000, 1: 3_000_000, 2: None}))
    assert row["solved"] == 2 and row["env_steps_to_solved_median"] == 2_000_000
    assert row["env_steps_to_solved_max"] is None  # not every seed solved: no maximum to report
    assert row["changes"] == {"pqn.epochs": "1"} and row["best_validation_min"][2] == 0.5
    timed = rs.with_seconds(row, 100_000.0)
    assert timed["train_s_to_solved"] == {0: 10.0, 1: 30.0, 2: None} and timed["train_s_to_solved_median"] == 20.0
