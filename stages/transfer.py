"""DVC stage `transfer`: scanned test objects + surface models -> artifacts/transfer/grasps.json."""

from surfgrasp.pipeline.session import stage_session
from surfgrasp.pipeline.transfer import run_transfer


def main() -> None:
    with stage_session("transfer", ["transfer", "sim.pregrasp_offset_m", "ndf.transfer"]) as s:
        s.finish(run_transfer(s.cfg, s.ws, s.trace))


if __name__ == "__main__":
    main()
