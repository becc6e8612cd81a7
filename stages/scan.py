"""DVC stage `scan`: val and test objects on the PyBullet table -> artifacts/scans/<object>__yaw<k>.npz."""

from surfgrasp.pipeline.scan import scan_objects
from surfgrasp.pipeline.session import stage_session


def main() -> None:
    with stage_session("scan", ["sim"]) as s:
        metrics = scan_objects(
            s.cfg.sim,
            s.cfg.sim.scan,
            s.cfg.sim.scan_seed,
            s.ws,
            s.trace,
            yaws=s.cfg.sim.scan_yaws,
            processes=s.cfg.sim.scan_processes,
        )
        s.finish(metrics)


if __name__ == "__main__":
    main()
