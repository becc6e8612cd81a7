"""DVC stage `train_ablation`: the surface models of ``ablation.surfaces`` again, with
`ablation.hyper_mode` -> artifacts/ablation_models/<surface>/ (the film/full ablation of Table 3).

Trained as stage `train` trains (``train.processes`` at a time); ``python
stages/train_ablation.py handle`` trains only that one.
"""

import sys

from surfgrasp.pipeline.parallel import run_concurrently
from surfgrasp.pipeline.session import setup_logging, stage_config
from surfgrasp.pipeline.train import train_ablation_piece


def main(surfaces: list[str]) -> None:
    cfg = stage_config("train_ablation")
    allowed = list(cfg.ablation.surfaces)
    unknown = [s for s in surfaces if s not in allowed]
    if unknown:
        print(
            f"stage train_ablation: error: surface {unknown[0]!r} is not in ablation.surfaces {allowed}",
            file=sys.stderr,
        )
        raise SystemExit(2)
    setup_logging()
    run_concurrently(train_ablation_piece, surfaces or allowed, cfg.train.processes)


if __name__ == "__main__":
    main(sys.argv[1:])
