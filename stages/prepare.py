"""DVC stage `prepare`: object meshes, collision models and expert grasps -> data/meshes/."""

from surfgrasp.pipeline.prepare import prepare_objects
from surfgrasp.pipeline.session import stage_session


def main() -> None:
    with stage_session("prepare", ["data.prepare"]) as s:
        s.finish(prepare_objects(s.cfg.data.prepare, s.ws, s.trace))


if __name__ == "__main__":
    main()
