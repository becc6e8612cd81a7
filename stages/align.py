"""DVC stage `align`: whole-object self-alignment (paper Table 1) -> artifacts/align/."""

from surfgrasp.pipeline.align import run_align
from surfgrasp.pipeline.session import stage_session


def main() -> None:
    with stage_session("align", ["device", "model", "align"]) as s:
        metrics = run_align(s.cfg.align, s.cfg.model, s.ws, s.run, s.trace, s.cfg.device)
        s.finish(metrics)


if __name__ == "__main__":
    main()
