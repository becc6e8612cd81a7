import pytest

from surfgrasp.eval.stats import success_summary, wilson_interval


@pytest.mark.parametrize(
    "k, n, low, high",
    [(8, 10, 0.4902, 0.9433), (0, 10, 0.0, 0.2775), (10, 10, 0.7225, 1.0), (50, 100, 0.4038, 0.5962)],
)
def test_wilson_interval_known_values(k, n, low, high):
    lo, hi = wilson_interval(k, n)
    assert lo == pytest.approx(low, abs=1e-4) and hi == pytest.approx(high, abs=1e-4)


def test_summary_counts_motion_of_held_objects_only():
    s = success_summary([True, True, False], [0.2, 0.4, 5.0])
    assert s["success_rate"] == pytest.approx(2 / 3)
    assert s["post_grasp_motion_cm"] == pytest.approx(0.3)
    assert s["n"] == 3 and s["ci_low"] < 2 / 3 < s["ci_high"]


@pytest.mark.parametrize("n", [1, 4, 6, 9, 23, 65])
def test_wilson_bounds_are_exact_at_none_and_all(n):
    assert wilson_interval(0, n)[0] == 0.0 and wilson_interval(n, n)[1] == 1.0
    assert 0.0 < wilson_interval(0, n)[1] < 1.0 and 0.0 < wilson_interval(n, n)[0] < 1.0
