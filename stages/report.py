"""DVC stage `report`: the paper's tables beside ours, with plots -> artifacts/report/."""

from dataclasses import asdict

from surfgrasp.artifacts import REPORT_FILE
from surfgrasp.pipeline.report import PLOTS, build_report
from surfgrasp.pipeline.session import stage_session


def main() -> None:
    keys = [
        "report",
        "sim.lift_height_m",
        "sim.hold_s",
        "sim.success_lift_fraction",
        "sim.success_contact_dist_m",
        "data.prepare.seed",
        "data.prepare.test_seed",
        "sim.scan_seed",
        "sim.scan_yaws",
    ]
    with stage_session("report", keys) as s:
        out = s.ws.report_dir
        out.mkdir(parents=True, exist_ok=True)
        p = s.cfg.data.prepare
        seeds = {
            "seed": p.seed,
            "test_seed": p.test_seed,
            "scan_seed": s.cfg.sim.scan_seed,
            "scan_yaws": s.cfg.sim.scan_yaws,
        }
        metrics = build_report(s.ws, out, asdict(s.cfg.sim), s.cfg.report.experiment_note, seeds)
        for name in (REPORT_FILE, *PLOTS):
            s.run.log_artifact(out / name, "report")
        s.finish(metrics)
        print(f"report: {out / 'report.md'}")


if __name__ == "__main__":
    main()
