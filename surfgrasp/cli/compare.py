"""`surfgrasp compare`: a table of some MLflow runs' differing params and key metrics.

    surfgrasp compare                      # the latest sweep's jobs
    surfgrasp compare --sweep 2026-12-13_14-05-09 --markdown cmp.md --csv cmp.csv
    surfgrasp compare RUN_ID RUN_ID ... --metric 'evaluate.*.ours.success_rate'

The comparison itself is surfgrasp/sweep/compare.py.
"""

from __future__ import annotations

import argparse
import logging
import os
from pathlib import Path
from urllib.parse import urlparse

from surfgrasp import io
from surfgrasp.cli.common import CliError, ExitCode, check_output, load_params_file
from surfgrasp.sweep.compare import DEFAULT_METRICS, CompareError, compare

# The stores MLflow's client can open (a path without a scheme is a file store).
TRACKING_SCHEMES = ("sqlite", "http", "https", "file", "postgresql", "mysql", "mssql", "databricks")


def add_compare(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "compare",
        help="table of runs' differing params and key metrics (MLflow)",
        description="Compare the jobs of a sweep, or any MLflow runs, in the terminal.",
    )
    p.add_argument("run_ids", nargs="*", help="MLflow run ids (default: the jobs of --sweep)")
    p.add_argument(
        "--sweep", default=None, help="sweep id (its directory name) or parent run id; default: latest"
    )
    p.add_argument(
        "--metric",
        action="append",
        default=None,
        metavar="GLOB",
        help=f"metric name pattern, repeatable (default: {' '.join(DEFAULT_METRICS)})",
    )
    p.add_argument("--all-metrics", action="store_true", help="every metric the runs logged")
    p.add_argument("--csv", type=Path, default=None, help="also write one row per run as CSV")
    p.add_argument("--markdown", type=Path, default=None, help="also write the table as Markdown")
    p.add_argument(
        "--tracking-uri", default=None, help="default: MLFLOW_TRACKING_URI, params.yaml, <root>/mlflow.db"
    )
    p.add_argument(
        "--experiment", default=None, help="MLflow experiment (default: params.yaml tracking.experiment)"
    )
    p.set_defaults(handler=run_compare_cmd)
    return p


def _tracking(args: argparse.Namespace) -> tuple[str, str]:
    from surfgrasp.artifacts import find_root
    from surfgrasp.tracking.mlflow_run import TrackingUriError, check_tracking_uri, default_tracking_uri

    try:
        root = find_root()
    except FileNotFoundError:
        root = None
    configured, experiment = "", "surfgrasp"
    if root is not None and (root / "params.yaml").is_file():
        tracking = load_params_file(root / "params.yaml").tracking
        configured, experiment = tracking.tracking_uri, tracking.experiment
    if args.tracking_uri:
        try:
            uri = check_tracking_uri(args.tracking_uri, "--tracking-uri")  # names no password
        except TrackingUriError as err:
            raise CliError(str(err)) from None
        scheme = urlparse(uri).scheme.split("+")[0]
        if scheme and scheme not in TRACKING_SCHEMES:
            raise CliError(
                f"--tracking-uri {uri}: unsupported scheme '{scheme}' (use one of "
                f"{', '.join(TRACKING_SCHEMES)}, e.g. sqlite:///$PWD/mlflow.db or http://127.0.0.1:5000)"
            )
    elif root is not None:
        uri = default_tracking_uri(root, configured)
    else:
        raise CliError("outside a surfgrasp project: pass --tracking-uri")
    return uri, args.experiment or experiment


def run_compare_cmd(args: argparse.Namespace) -> int:
    from mlflow.exceptions import MlflowException
    from mlflow.tracking import MlflowClient

    from surfgrasp.tracking.mlflow_run import HTTP_DEFAULTS, bounded_http

    check_output(args.markdown, "--markdown")
    check_output(args.csv, "--csv")
    uri, experiment = _tracking(args)
    patterns = ["*"] if args.all_metrics else (args.metric or list(DEFAULT_METRICS))
    bounded_http()  # a server that does not answer: one line after seconds, not minutes
    logging.getLogger("urllib3").setLevel(logging.ERROR)  # its retry warnings: the error says it
    try:
        result = compare(MlflowClient(tracking_uri=uri), experiment, args.run_ids, args.sweep, patterns)
    except CompareError as err:
        raise CliError(f"{err} ({uri})") from err
    except MlflowException as err:
        if not urlparse(uri).scheme.startswith("http"):
            raise
        waited = os.environ.get("MLFLOW_HTTP_REQUEST_TIMEOUT", HTTP_DEFAULTS["MLFLOW_HTTP_REQUEST_TIMEOUT"])
        raise CliError(
            f"--tracking-uri {uri}: the MLflow server did not answer ({waited} s a request; "
            f"MLFLOW_HTTP_REQUEST_TIMEOUT and MLFLOW_HTTP_REQUEST_MAX_RETRIES set the wait): "
            f"{type(err).__name__}"
        ) from err
    print(result.text())
    if args.markdown:
        io.write_text(args.markdown, result.markdown())
    if args.csv:
        io.write_text(args.csv, result.csv())
    return ExitCode.OK
