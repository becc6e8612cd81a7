"""DVC stage `precision`: Table 2 (spatial precision and lift success on test mugs).

Writes metrics/precision.json and artifacts/precision/."""

from surfgrasp.pipeline.precision import run_precision
from surfgrasp.pipeline.session import stage_session

# What run_precision reads (dvc.yaml lists the same); `sim` drives the scans' lift trials.
PARAMS = [
    "transfer.seed",
    "transfer.candidates",
    "transfer.fit",
    "transfer.max_fit_error",
    "transfer.max_opening_m",
    "transfer.opening",
    "transfer.precision",
    "transfer.rows",
    "sim",
    "evaluate.processes",
    "ndf.transfer",
]


def main() -> None:
    with stage_session("precision", PARAMS) as s:
        s.finish(run_precision(s.cfg, s.ws, s.trace))


if __name__ == "__main__":
    main()
