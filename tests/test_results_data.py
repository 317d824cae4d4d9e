"""Results are described by data: a reported variant's row label and group are keys of its YAML config
(`run.label`, `run.group`), and scripts/make_figures.py (`lfjax.tools.table_rows`) reads them from there."""

import glob
from pathlib import Path

import yaml

from lfjax.config import load_config

ROOT = Path(__file__).resolve().parents[1]
RUNS = ROOT / "results" / "runs"


def _make_figures():
    """Where scripts/make_figures.py finds its rows and their labels (`lfjax.tools.table_rows`), its label cache
    emptied."""
    from lfjax.tools import table_rows

    table_rows.variant_meta.cache_clear()
    return table_rows


def _own_keys(path: Path) -> dict:
    """The run keys a config file sets itself (not those it inherits)."""
    return (yaml.safe_load(path.read_text()) or {}).get("run") or {}


def test_every_reported_variant_sets_its_label_and_group():
    mf = _make_figures()
    missing = []
    for v in sorted(set(mf.reported_variants(RUNS)) | set(mf.ROW_ORDER)):
        path = ROOT / "configs" / f"{v}.yaml"
        if not path.is_file() and (RUNS / v / "variant.yaml").is_file():
            meta = yaml.safe_load((RUNS / v / "variant.yaml").read_text())
            missing += [f"{v}/variant.yaml: {k}" for k in ("label", "group") if not meta.get(k)]
            continue
        if not path.is_file():
            # a validation-selected copy of a configured run (scripts/select_policy.py) has no config of its own
            seeds = sorted((RUNS / v).glob("seed*"))
            assert seeds and all((s / "selection.json").is_file() for s in seeds), f"{v} has no configs/{v}.yaml"
            continue
        own = _own_keys(path)
        missing += [f"configs/{v}.yaml: {k}" for k in ("label", "group") if not own.get(k)]
    assert not missing, "reported variants without their row label or group: " + ", ".join(missing)


def test_a_row_without_a_config_is_the_program_its_variant_yaml_names():
    # a row trained with a flag (variant.yaml: a shipped config + --snapshot-every) must be that config's
    # program, or its snapshots score another learner: every recorded leg equals it but for the run's names
    from lfjax.config import config_diff, load_record, to_dict

    described = sorted(RUNS.glob("*/variant.yaml"))
    assert len(described) >= 8
    for path in described:
        meta = yaml.safe_load(path.read_text())
        config = to_dict(load_config(meta["config"]))
        config["run"] |= {"name": path.parent.name, "snapshot_every": meta["snapshot_every"]}
        for record in sorted(path.parent.glob("config*.yaml")):
            diff = config_diff(config, to_dict(load_record(record)))
            assert {d.split(":")[0] for d in diff} <= {"run.label", "run.group"}, (record, diff)
        assert not (ROOT / "configs" / f"{path.parent.name}.yaml").is_file(), f"{path}: and a config of that name"


def test_make_figures_reads_a_rows_variant_yaml(tmp_path, monkeypatch):
    mf = _make_figures()
    monkeypatch.setattr(mf, "RESULTS", tmp_path)
    (tmp_path / "runs" / "full_redrawn").mkdir(parents=True)
    (tmp_path / "runs" / "full_redrawn" / "variant.yaml").write_text("config: full\nsnapshot_every: 3\n"
                                                                     "label: Full, drawn again\ngroup: ours\n")
    assert mf.variant_meta("full_redrawn") == ("Full, drawn again", "ours")
    assert mf.variant_meta("pqn_snapshots") == (mf.UNCONFIGURED[0].format(name="pqn_snapshots"), mf.UNCONFIGURED[1])


def test_no_config_inherits_a_label_it_does_not_set():
    # a label names one variant, as `name` does: a child that inherited its parent's would report as the parent
    inherited = [f for f in sorted(glob.glob(str(ROOT / "configs" / "*.yaml")))
                 if load_config(f).run.label and "label" not in _own_keys(Path(f))]
    assert not inherited, "configs that inherit a row label: " + ", ".join(Path(f).name for f in inherited)


def test_make_figures_reads_label_and_group_from_the_yaml(tmp_path, monkeypatch):
    (tmp_path / "full.yaml").write_text(f"inherit: {ROOT / 'configs' / 'full.yaml'}\nrun:\n  name: full\n"
                                        "  label: Full, relabelled\n  group: a group of its own\n")
    (tmp_path / "tiny_variant.yaml").write_text("run:\n  name: tiny_variant\n")  # no label: its name
    monkeypatch.setenv("LFJAX_CONFIGS", str(tmp_path))  # looked up before the shipped configs
    mf = _make_figures()
    assert mf.variant_meta("full") == ("Full, relabelled", "a group of its own")
    assert mf._label("full") == "Full, relabelled" and mf._group("full") != mf.PAPER_GROUP
    assert mf.variant_meta("tiny_variant") == ("tiny_variant", "")
    assert mf.variant_meta("no_per") == ("no_per", mf.PAPER_GROUP)  # the shipped configs still answer
    assert mf.variant_meta("no_such_variant") == (mf.UNCONFIGURED[0].format(name="no_such_variant"), mf.UNCONFIGURED[1])
