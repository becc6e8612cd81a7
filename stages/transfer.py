"""DVC stage `transfer`: scanned test objects + surface models -> artifacts/transfer/grasps.json."""

from surfgrasp.pipeline.session import stage_session
from surfgrasp.pipeline.transfer import run_transfer


def main() -> None:
    params = [
        "transfer",
        "sim.pregrasp_offset_m",
        "sim.scan_yaws",
        "ablation.hyper_mode",
        "ablation.rows",
        "ndf.transfer",
    ]
    with stage_session("transfer", params) as s:
        s.finish(run_transfer(s.cfg, s.ws, s.trace))


if __name__ == "__main__":
    main()
