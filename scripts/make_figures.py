#!/usr/bin/env python
"""Regenerate every table and figure of the reproduction from committed files only (`lfjax figures`).

Inputs: results/runs/<variant>/seed<k>/{policy.msgpack, log.jsonl.gz} (trained policies, params only) and the
baseline controllers. Outputs: results/table2.json, results/table2.md, results/figures/{fig3_success.png,
learning_curves.png}. Every policy is re-evaluated with the fixed evaluation key (cached per policy file
hash in results/eval_cache/, so a rerun with unchanged policies is fast). Each row's label and group (which
figure panel and table block it is in) are `run.label` and `run.group` of its configs/<variant>.yaml (or of
the run folder's variant.yaml, for a row trained from another config with a command-line flag).

    python scripts/make_figures.py [--episodes 500] [--variants full,no_per]

The flags and the logic live in `lfjax.tools.figures` (evaluations, training summaries), `lfjax.tools.table_rows`
(which rows, their labels and groups), `lfjax.tools.table2` (the Markdown) and `lfjax.tools.figure_plots`.
"""

from __future__ import annotations

import sys

from lfjax.tools.figures import main

if __name__ == "__main__":
    sys.exit(main(prog="scripts/make_figures.py"))
