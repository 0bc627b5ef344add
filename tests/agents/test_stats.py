import numpy as np
import pytest

from agents.stats import iqm, iqm_interval, mean_interval, paired_difference


def test_iqm_is_the_mean_of_the_middle_half():
    x = np.array([100.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, -100.0])
    # sorted: -100, 1, 2, 3, 4, 5, 6, 100 -> middle half 2, 3, 4, 5
    assert iqm(x) == pytest.approx(3.5)


def test_iqm_interval_covers_the_population_iqm():
    # 95 % intervals from 100 independent samples of 10 runs: coverage near 0.95 (well inside 0.85..1)
    rng = np.random.default_rng(1)
    hits = 0
    for k in range(100):
        s = rng.normal(0.5, 0.1, size=10)
        ci = iqm_interval(s, n_resamples=500, seed=k)
        assert ci.low <= ci.point <= ci.high
        hits += ci.low <= 0.5 <= ci.high
    assert 0.80 <= hits / 100 <= 1.0


def test_stratified_interval_pools_tasks_and_resamples_within_them():
    a = np.column_stack([np.linspace(0.0, 0.1, 6), np.linspace(0.9, 1.0, 6)])
    ci = iqm_interval(a, n_resamples=2000)
    assert ci.n == 12
    assert ci.point == pytest.approx(iqm(a.ravel()))
    # resampling within strata keeps 6 values of each task: the pooled IQM stays near 0.5
    assert 0.35 < ci.low < ci.point < ci.high < 0.65


def test_constant_scores_give_a_degenerate_interval():
    ci = iqm_interval([0.3, 0.3, 0.3])
    assert (ci.low, ci.point, ci.high) == (0.3, 0.3, 0.3)


def test_paired_difference_sees_a_small_consistent_gain():
    rng = np.random.default_rng(2)
    base = rng.normal(1.0, 0.3, size=100)  # large spread between episodes
    better = base + 0.01 + rng.normal(0.0, 0.001, size=100)  # small gain on every episode
    d, wins = paired_difference(better, base)
    assert d.low > 0.0 and d.point == pytest.approx(0.01, abs=1e-3)
    assert wins == 1.0
    # unpaired intervals overlap completely: pairing is what shows the gain
    assert mean_interval(better).low < mean_interval(base).high


def test_bad_shapes_are_errors():
    with pytest.raises(ValueError, match="equal lengths"):
        paired_difference([1.0, 2.0], [1.0])
    with pytest.raises(ValueError, match="finite"):
        iqm_interval([1.0, float("nan")])
