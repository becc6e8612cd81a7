"""DVC stage `train_ablation@<surface>`: the surface model again, with `ablation.hyper_mode`
-> artifacts/ablation_models/<surface>/ (the film/full ablation of Table 3)."""

import sys
from dataclasses import replace

from surfgrasp.artifacts import SURFACES
from surfgrasp.pipeline.session import stage_session
from surfgrasp.pipeline.train import train_surface


def main(surface: str) -> None:
    if surface not in SURFACES:
        raise SystemExit(f"unknown surface {surface!r}; expected one of {SURFACES}")
    keys = [
        "device",
        "model",
        "ablation",
        "train.seed",
        f"train.surfaces.{surface}",
        "train.snapshots",
        "train.log_every",
    ]
    with stage_session(f"train_ablation_{surface}", keys) as s:
        t, mode = s.cfg.train, s.cfg.ablation.hyper_mode
        if surface not in s.cfg.ablation.surfaces:
            raise SystemExit(
                f"surface {surface!r} is not in ablation.surfaces {list(s.cfg.ablation.surfaces)}"
            )
        model_cfg = replace(s.cfg.model, hyper=replace(s.cfg.model.hyper, mode=mode))
        metrics = train_surface(
            surface,
            getattr(t.surfaces, surface),
            model_cfg,
            t.seed,
            s.ws,
            s.run,
            s.trace,
            t.snapshots,
            t.log_every,
            s.cfg.device,
            out_dir=s.ws.ablation_model_dir(surface),
            checkpoint_dir=s.ws.ablation_checkpoint_dir(surface),
        )
        s.finish(metrics)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "")
