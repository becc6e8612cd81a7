"""DVC stage `evaluate`: PyBullet lift trials of every transferred grasp -> metrics/evaluate.json."""

from surfgrasp.artifacts import write_trials
from surfgrasp.pipeline.evaluate import load_attempts, run_attempts, summarise, trace_trials, trial_rows
from surfgrasp.pipeline.session import stage_session
from surfgrasp.tracking.mlflow_run import numeric_leaves


def main() -> None:
    with stage_session("evaluate", ["sim", "evaluate"]) as s:
        e = s.cfg.evaluate
        attempts = load_attempts(s.ws)
        # The `sim` group is a SimConfig (plus the scan camera, unused here).
        results = run_attempts(attempts, s.ws, s.cfg.sim, e.processes, e.record_every_steps)
        lenient = run_attempts(attempts, s.ws, e.lenient, e.processes)  # the same grasps, sim=lenient
        write_trials(s.ws, trial_rows(attempts, results, lenient))
        trace_trials(s.trace, attempts, results, s.ws, e.trace_points)
        metrics = summarise(attempts, results, lenient)
        s.run.log_metrics(numeric_leaves(metrics))
        s.finish(metrics)


if __name__ == "__main__":
    main()
