#!/usr/bin/env python
"""Regenerate every table and figure of the reproduction from committed files only (`lfjax figures`).

    python scripts/make_figures.py [--episodes 500] [--variants full,no_per]

`--help` says what it reads and writes. The flags and the logic live in `lfjax.tools.figures` (evaluations,
training summaries), `lfjax.tools.table_rows` (which rows, their labels and groups), `lfjax.tools.table2` (the
Markdown) and `lfjax.tools.figure_plots`.
"""

from __future__ import annotations

import sys

from lfjax.tools.figures import main

if __name__ == "__main__":
    sys.exit(main(prog="scripts/make_figures.py"))
