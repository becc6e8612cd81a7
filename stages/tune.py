"""DVC stage `tune`: transfer settings chosen on the val split -> artifacts/tune/choices.json."""

from surfgrasp import io
from surfgrasp.pipeline.session import stage_session
from surfgrasp.pipeline.tune import run_tune


def main() -> None:
    with stage_session("tune", ["tune", "transfer", "sim"]) as s:
        choices, metrics, trials = run_tune(s.cfg, s.ws)
        with io.atomic_dir(s.ws.tune_dir) as out:
            io.write_json(out / "trials.json", {"trials": trials})
            io.write_json(out / "choices.json", choices.to_json())
        s.finish(metrics)


if __name__ == "__main__":
    main()
