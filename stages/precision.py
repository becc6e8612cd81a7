"""DVC stage `precision`: Table 2 (spatial precision on test mugs) -> metrics/, artifacts/precision/."""

from surfgrasp.pipeline.precision import run_precision
from surfgrasp.pipeline.session import stage_session

# What run_precision reads (dvc.yaml lists the same).
PARAMS = ["transfer.seed", "transfer.candidates", "transfer.fit", "transfer.max_fit_error",
          "transfer.max_opening_m", "transfer.precision", "sim.pregrasp_offset_m", "ndf.transfer"]


def main() -> None:
    with stage_session("precision", PARAMS) as s:
        s.finish(run_precision(s.cfg.transfer, s.cfg.sim.pregrasp_offset_m, s.ws, s.trace,
                               ndf_cfg=s.cfg.ndf.transfer))


if __name__ == "__main__":
    main()
