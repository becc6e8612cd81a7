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


def test_object_interval_is_wider_than_wilson_when_yaws_of_an_object_agree():
    from surfgrasp.eval.stats import intraclass_correlation, object_interval, wilson_interval

    # 16 objects x 3 yaws, every yaw of an object alike: the objects are the sample
    correlated = [[True] * 3] * 10 + [[False] * 3] * 6
    obj = object_interval(correlated)
    low, high = wilson_interval(30, 48)
    assert obj["object_rate"] == 10 / 16 and obj["n_objects"] == 16 and obj["icc"] == 1.0
    assert obj["object_ci_low"] < low and obj["object_ci_high"] > high
    assert (obj["object_ci_low"], obj["object_ci_high"]) == wilson_interval(10, 16)
    # yaws that vary within every object alike carry no object effect: Wilson over trials
    independent = [[True, True, False]] * 16
    assert intraclass_correlation(independent) == 0.0
    ind = object_interval(independent)
    assert abs(ind["object_ci_low"] - wilson_interval(32, 48)[0]) < 1e-12
    # all lifted: the ICC is not estimable, the interval is over objects, not over 48 trials
    assert object_interval([[True] * 3] * 16)["object_ci_low"] == wilson_interval(16, 16)[0]


def test_success_summary_groups_trials_by_object():
    from surfgrasp.eval.stats import success_summary

    ok = [True, True, True, False, False, False]
    s = success_summary(ok, [0.1] * 6, ["a", "a", "a", "b", "b", "b"])
    assert s["n"] == 6 and s["n_objects"] == 2 and s["object_rate"] == 0.5
    assert s["object_ci_high"] - s["object_ci_low"] > s["ci_high"] - s["ci_low"]
    assert "n_objects" not in success_summary(ok, [0.1] * 6)
