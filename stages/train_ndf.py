"""DVC stage `train_ndf`: the NDF baseline's occupancy network -> artifacts/models/ndf/."""

from surfgrasp.pipeline.session import stage_session
from surfgrasp.pipeline.train_ndf import train_ndf


def main() -> None:
    keys = ["device", "ndf.model", "ndf.train", "data.sdf", "data.prepare.families"]
    with stage_session("train_ndf", keys) as s:
        s.finish(train_ndf(s.cfg, s.ws, s.run, s.trace))


if __name__ == "__main__":
    main()
