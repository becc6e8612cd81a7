"""DVC stage `auto`: `--surface auto` calibrated on val -> artifacts/auto/calibration.json."""

from surfgrasp import io
from surfgrasp.pipeline.auto import run_auto
from surfgrasp.pipeline.session import stage_session


def main() -> None:
    with stage_session("auto", ["auto", "transfer", "sim"]) as s:
        calibration, metrics, fits = run_auto(s.cfg, s.ws, s.trace)
        with io.atomic_dir(s.ws.auto_dir) as out:
            io.write_json(out / "fits.json", {"objects": fits})
            io.write_json(out / "calibration.json", calibration.to_json())
        s.finish(metrics)


if __name__ == "__main__":
    main()
