"""DVC stage `train`: one self-aligning local-surface model per surface -> artifacts/models/<surface>/.

``python stages/train.py`` trains every surface, ``train.processes`` at a time (one process
and ``train.torch_threads`` each); ``python stages/train.py rim`` trains only that one.
"""

import sys

from surfgrasp.artifacts import SURFACES
from surfgrasp.pipeline.parallel import run_concurrently
from surfgrasp.pipeline.session import setup_logging, stage_config
from surfgrasp.pipeline.train import train_piece


def main(surfaces: list[str]) -> None:
    unknown = [s for s in surfaces if s not in SURFACES]
    if unknown:  # bad input: one line, exit status 2 (as a bad params.yaml)
        print(
            f"stage train: error: unknown surface {unknown[0]!r}; expected one of {', '.join(SURFACES)}",
            file=sys.stderr,
        )
        raise SystemExit(2)
    setup_logging()
    cfg = stage_config("train")
    run_concurrently(train_piece, surfaces or list(SURFACES), cfg.train.processes)


if __name__ == "__main__":
    main(sys.argv[1:])
