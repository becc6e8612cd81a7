"""DVC stage `train@<surface>`: one self-aligning local-surface model -> artifacts/models/<surface>/."""

import sys

from surfgrasp.artifacts import SURFACES
from surfgrasp.pipeline.session import stage_session
from surfgrasp.pipeline.train import train_surface


def main(surface: str) -> None:
    if surface not in SURFACES:  # bad input: one line, exit status 2 (as a bad params.yaml)
        print(
            f"stage train: error: unknown surface {surface!r}; expected one of {', '.join(SURFACES)}",
            file=sys.stderr,
        )
        raise SystemExit(2)
    keys = [
        "device",
        "model",
        "train.seed",
        f"train.surfaces.{surface}",
        "train.snapshots",
        "train.log_every",
    ]
    with stage_session(f"train_{surface}", keys) as s:
        t = s.cfg.train
        metrics = train_surface(
            surface,
            getattr(t.surfaces, surface),
            s.cfg.model,
            t.seed,
            s.ws,
            s.run,
            s.trace,
            t.snapshots,
            t.log_every,
            s.cfg.device,
        )
        s.finish(metrics)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "")
