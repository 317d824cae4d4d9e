"""Results are described by data: a reported variant's row label and group are keys of its YAML config
(`run.label`, `run.group`), and scripts/make_figures.py reads them from there."""

import glob
import importlib.util
from pathlib import Path

import yaml

from lfjax.config import load_config

ROOT = Path(__file__).resolve().parents[1]
RUNS = ROOT / "results" / "runs"


def _make_figures():
    """scripts/make_figures.py imported afresh (its label cache starts empty; the scripts are not a package)."""
    spec = importlib.util.spec_from_file_location("make_figures", ROOT / "scripts" / "make_figures.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _own_keys(path: Path) -> dict:
    """The run keys a config file sets itself (not those it inherits)."""
    return (yaml.safe_load(path.read_text()) or {}).get("run") or {}


def test_every_reported_variant_sets_its_label_and_group():
    mf = _make_figures()
    missing = []
    for v in sorted(set(mf.reported_variants(RUNS)) | set(mf.ROW_ORDER)):
        path = ROOT / "configs" / f"{v}.yaml"
        if not path.is_file():
            # a validation-selected copy of a configured run (scripts/select_policy.py) has no config of its own
            seeds = sorted((RUNS / v).glob("seed*"))
            assert seeds and all((s / "selection.json").is_file() for s in seeds), f"{v} has no configs/{v}.yaml"
            continue
        own = _own_keys(path)
        missing += [f"configs/{v}.yaml: {k}" for k in ("label", "group") if not own.get(k)]
    assert not missing, "reported variants without their row label or group: " + ", ".join(missing)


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
