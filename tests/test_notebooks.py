"""Every notebook executes top to bottom with small settings (the .ipynb is what Colab users open), from a
folder outside the checkout, so it can reach configs and results only through the installed package."""

import os
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

ROOT = Path(__file__).resolve().parents[1]
SMALL = {"LFJAX_TOUR_EPISODES": "8", "LFJAX_QUICKSTART_CONFIG": "pqn_smoke", "LFJAX_QUICKSTART_STEPS": "20480",
         "LFJAX_QUICKSTART_EVAL": "8", "LFJAX_TABLE2_EPISODES": "8"}
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_executes(path, monkeypatch, tmp_path):
    for k, v in SMALL.items():
        monkeypatch.setenv(k, v)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.delenv("PYTHONPATH", raising=False)
    nb = nbformat.read(path, as_version=4)
    outside = tmp_path / "elsewhere"  # not the checkout: no configs/, results/ or notebooks/ beside the kernel
    outside.mkdir()
    NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(outside)}}).execute()
    assert not any(o.get("output_type") == "error" for c in nb.cells for o in c.get("outputs", []))


def test_notebooks_are_paired_and_stripped():
    for nb_path in NOTEBOOKS:
        assert nb_path.with_suffix(".py").is_file(), nb_path
        nb = nbformat.read(nb_path, as_version=4)
        assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code"), f"{nb_path} has outputs"
    assert os.path.exists(ROOT / "notebooks" / "01_environment_tour.ipynb")
