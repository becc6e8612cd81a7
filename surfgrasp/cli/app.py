"""`surfgrasp`'s entry point: one module per command group, registered in ``SUBCOMMANDS``.

    surfgrasp transfer --cloud scan.ply --surface handle --out grasp.json   # cli/transfer.py
    surfgrasp try --mesh my_mug.obj --yaw 30                                # cli/sim.py (lift, try)
    surfgrasp sweep -m transfer.fit.steps=50,100                            # cli/sweep.py -> Hydra
    surfgrasp compare --sweep ID                                            # cli/compare.py

Exit status (ExitCode, README): 0 success, 1 grasp rejected or failed lift, 2 bad input
(one line naming it), 3 internal error (one line; the traceback with -v).
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
import traceback
from collections.abc import Callable, Sequence

from surfgrasp.cli.common import (
    CliError,
    ExitCode,
    OneLineParser,
    add_verbose,
    import_pybullet_quietly,
    one_line,
)
from surfgrasp.cli.compare import add_compare
from surfgrasp.cli.sim import add_lift, add_try
from surfgrasp.cli.sweep import add_sweep
from surfgrasp.cli.transfer import add_transfer

__all__ = ["SUBCOMMANDS", "CliError", "ExitCode", "build_parser", "main"]

SUBCOMMANDS: tuple[Callable[[argparse._SubParsersAction], argparse.ArgumentParser], ...] = (
    add_transfer,
    add_lift,
    add_try,
    add_sweep,
    add_compare,
)


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(
        prog="surfgrasp",
        description="Grasp transfer with self-aligning local-surface models: one object, sweeps, runs.",
        epilog="exit status: 0 success, 1 grasp rejected or failed lift, 2 bad input, 3 internal error",
    )
    parser.add_argument(
        "-v",
        "--verbose",
        action="store_true",
        help="log progress to stderr; print the traceback of an internal error",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    for add in SUBCOMMANDS:
        p = add(sub)
        if p.add_help:  # not `sweep`, whose arguments go to Hydra
            add_verbose(p)
    return parser


def _run(args: argparse.Namespace) -> int:
    """The handler's exit status; every error becomes one line on stderr."""
    prog = f"surfgrasp {args.command}"
    try:
        return int(args.handler(args))
    except CliError as err:
        print(f"{prog}: error: {one_line(str(err))}", file=sys.stderr)
        return ExitCode.BAD_INPUT
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130  # 128 + SIGINT, as shells report it
    except Exception as err:  # noqa: BLE001  (a bug or an environment failure, never the user's input)
        if args.verbose:
            traceback.print_exc()
        hint = "" if args.verbose else " (run with -v for the traceback)"
        print(f"{prog}: internal error: {type(err).__name__}: {one_line(str(err))}{hint}", file=sys.stderr)
        return ExitCode.INTERNAL


def stdout_for_results_only() -> None:
    """Point file descriptor 1 at stderr and keep Python's ``sys.stdout`` on the real stdout:
    Open3D, RPly and PyBullet print warnings from C to descriptor 1, which would break the
    JSON line a command prints there. For the console command only (``entry``): a caller of
    :func:`main` in-process keeps its own streams."""
    sys.stdout.flush()
    results = os.fdopen(os.dup(1), "w", buffering=1, encoding=sys.stdout.encoding or "utf-8")
    os.dup2(2, 1)
    sys.stdout = results


def entry() -> None:
    """The ``surfgrasp`` console command and ``python -m surfgrasp.cli``."""
    stdout_for_results_only()
    sys.exit(main())


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    lead = next((i for i, a in enumerate(argv) if a not in ("-v", "--verbose")), len(argv))
    if argv[lead : lead + 1] == ["sweep"]:  # Hydra parses its own command line (-m, overrides, --cfg)
        from surfgrasp.sweep.app import main as sweep_main

        return sweep_main(argv[lead + 1 :])
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exit_:  # --help (0) or a one-line usage error (2)
        return exit_.code if isinstance(exit_.code, int) else ExitCode.BAD_INPUT
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
        stream=sys.stderr,
    )
    import_pybullet_quietly()  # the config and the simulator import it
    return _run(args)
