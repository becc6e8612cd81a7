"""DVC stage `sample`: DeepSDF-style SDF samples per mesh -> data/sdf/."""

from surfgrasp.pipeline.sample import sample_all
from surfgrasp.pipeline.session import stage_session


def main() -> None:
    with stage_session("sample", ["data.sdf"]) as s:
        s.finish(sample_all(s.cfg.data.sdf, s.ws, s.trace))


if __name__ == "__main__":
    main()
