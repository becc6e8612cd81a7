"""The differing params and key metrics of some runs, without the UI (`surfgrasp compare`,
whose command line is surfgrasp/cli/compare.py).

    surfgrasp compare                      # the latest sweep's jobs
    surfgrasp compare --sweep 2026-12-13_14-05-09 --markdown cmp.md --csv cmp.csv
    surfgrasp compare RUN_ID RUN_ID ... --metric 'evaluate.*.ours.success_rate'

The printed and Markdown tables have one column per run (params, then metrics, as rows);
the CSV has one row per run, for pandas and spreadsheets.
"""

from __future__ import annotations

import csv
import fnmatch
import io as _io
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

# The figures of the paper's tables and the sweep's own bookkeeping.
DEFAULT_METRICS = (
    "evaluate.*.ours.success_rate",
    "evaluate.*.ours.post_grasp_motion_cm",
    "precision.ours.*.pos_err_median_cm",
    "align.*.recon_chamfer_mean",
    "sweep.stages_run",
    "sweep.wall_s",
)


class CompareError(ValueError):
    """Nothing to compare: unknown sweep or run, or no runs."""


@dataclass
class RunRow:
    run_id: str
    name: str
    status: str
    params: dict[str, str]
    metrics: dict[str, float]


def _row(run: Any) -> RunRow:
    return RunRow(
        run.info.run_id,
        run.info.run_name or "",
        run.info.status,
        dict(run.data.params),
        dict(run.data.metrics),
    )


def find_sweep(client: Any, experiment_ids: list[str], sweep: str | None) -> Any:
    """The sweep's parent run: by run id, by sweep id (its directory name), or the latest."""
    from mlflow.exceptions import MlflowException

    if sweep:
        try:
            run = client.get_run(sweep)
        except MlflowException:  # not a run id: look it up as a sweep id below
            run = None
        if run is not None and run.data.tags.get("surfgrasp.role") == "sweep":
            return run
        filt = f"tags.`surfgrasp.role` = 'sweep' and tags.`surfgrasp.sweep` = '{sweep}'"
    else:
        filt = "tags.`surfgrasp.role` = 'sweep'"
    found = client.search_runs(
        experiment_ids, filter_string=filt, order_by=["attributes.start_time DESC"], max_results=1
    )
    if not found:
        raise CompareError(
            f"no sweep {sweep!r} in the tracking store" if sweep else "no sweep in the tracking store"
        )
    return found[0]


def sweep_runs(client: Any, experiment_ids: list[str], parent: Any) -> list[RunRow]:
    runs = client.search_runs(
        experiment_ids,
        filter_string=f"tags.`mlflow.parentRunId` = '{parent.info.run_id}' and tags.`surfgrasp.role` = 'job'",
        max_results=10_000,
    )
    rows = sorted(
        (_row(r) for r in runs),
        key=lambda r: int(r.name.split(":")[0].split()[-1]) if r.name.startswith("job ") else 0,
    )
    if not rows:
        raise CompareError(
            f"sweep {parent.data.tags.get('surfgrasp.sweep')} ({parent.info.run_id}) has no job runs"
        )
    return rows


def named_runs(client: Any, run_ids: Sequence[str]) -> list[RunRow]:
    from mlflow.exceptions import MlflowException

    rows = []
    for run_id in run_ids:
        try:
            rows.append(_row(client.get_run(run_id)))
        except MlflowException as err:
            raise CompareError(
                f"run {run_id}: not found in the tracking store ({err.__class__.__name__})"
            ) from err
    return rows


def differing_params(rows: Sequence[RunRow]) -> list[str]:
    """Param keys whose value (or presence) differs between runs; every key for one run."""
    keys = sorted({k for r in rows for k in r.params})
    if len(rows) == 1:
        return keys
    return [k for k in keys if len({r.params.get(k) for r in rows}) > 1]


def select_metrics(rows: Sequence[RunRow], patterns: Sequence[str]) -> list[str]:
    keys = sorted({k for r in rows for k in r.metrics})
    return [k for k in keys if any(fnmatch.fnmatchcase(k, p) for p in patterns)]


def _short(name: str) -> str:
    """'job 3: a=1 b=2' -> 'job 3' (the overrides are the param rows); other names cut to 24."""
    return name.split(":")[0] if name.startswith("job ") else name[:24]


def _fmt(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        return f"{value:.4g}"
    return str(value)


@dataclass
class Comparison:
    rows: list[RunRow]
    params: list[str]
    metrics: list[str]

    def field_table(self) -> tuple[list[str], list[list[str]]]:
        """(header, body) with one column per run."""
        header = ["", *(f"{_short(r.name)} [{r.run_id[:8]}]" for r in self.rows)]
        body = [["status", *(r.status for r in self.rows)]]
        body += [[k, *(_fmt(r.params.get(k)) for r in self.rows)] for k in self.params]
        body += [[k, *(_fmt(r.metrics.get(k)) for r in self.rows)] for k in self.metrics]
        return header, body

    def text(self) -> str:
        from tabulate import tabulate

        header, body = self.field_table()
        return tabulate(body, headers=header, tablefmt="simple", disable_numparse=True)

    def markdown(self) -> str:
        from tabulate import tabulate

        header, body = self.field_table()
        return tabulate(body, headers=header, tablefmt="github", disable_numparse=True) + "\n"

    def csv(self) -> str:
        buf = _io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(["run_id", "name", "status", *self.params, *self.metrics])
        for r in self.rows:
            writer.writerow(
                [
                    r.run_id,
                    r.name,
                    r.status,
                    *(r.params.get(k, "") for k in self.params),
                    *(repr(r.metrics[k]) if k in r.metrics else "" for k in self.metrics),
                ]
            )
        return buf.getvalue()


def compare(
    client: Any,
    experiment: str,
    run_ids: Sequence[str] = (),
    sweep: str | None = None,
    patterns: Sequence[str] = DEFAULT_METRICS,
) -> Comparison:
    """Compare the given runs, or the jobs of a sweep (the latest when neither is given)."""
    if run_ids and sweep:
        raise CompareError("give either --sweep or run ids, not both")
    found = client.get_experiment_by_name(experiment)
    if found is None:
        raise CompareError(f"no MLflow experiment '{experiment}' in the tracking store")
    ids = [found.experiment_id]
    rows = named_runs(client, run_ids) if run_ids else sweep_runs(client, ids, find_sweep(client, ids, sweep))
    return Comparison(rows, differing_params(rows), select_metrics(rows, patterns))
