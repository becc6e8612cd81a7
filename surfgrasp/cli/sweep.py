"""`surfgrasp sweep`: Hydra parses its own command line (-m, overrides, --cfg), so `main`
hands everything after `sweep` to surfgrasp/sweep/app.py; this parser entry is for --help."""

from __future__ import annotations

import argparse


def add_sweep(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    return sub.add_parser(
        "sweep",
        add_help=False,
        help="Hydra multirun over the pipeline (docs/sweeps.md)",
        description="surfgrasp sweep [-m] [hydra overrides]: see `surfgrasp sweep --help`.",
    )
