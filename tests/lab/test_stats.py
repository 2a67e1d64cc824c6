"""navmem_lab.stats: the intervals against closed forms, printed tables and hand-computed values."""
import math

import numpy as np
import pytest

import navmem
from navmem_lab.stats import (
    bootstrap_interval,
    confusion_matrix,
    mean_interval,
    student_t_cdf,
    student_t_quantile,
    wilson_interval,
)


def test_t_quantiles_match_closed_forms_and_the_printed_table():
    assert student_t_quantile(0.975, 1) == pytest.approx(math.tan(0.475 * math.pi), rel=1e-10)  # Cauchy
    assert student_t_quantile(0.975, 2) == pytest.approx(0.95 * math.sqrt(2 / (1 - 0.95 ** 2)), rel=1e-10)
    for df, t in [(3, 3.182446), (4, 2.776445), (9, 2.262157), (19, 2.093024), (29, 2.045230), (120, 1.979930)]:
        assert student_t_quantile(0.975, df) == pytest.approx(t, abs=2e-6)
    assert student_t_quantile(0.975, 100_000) == pytest.approx(1.959964, abs=1e-4)    # the normal's
    assert student_t_quantile(0.995, 4) == pytest.approx(4.604095, abs=2e-6)
    assert student_t_cdf(0.0, 5) == 0.5
    for x in (0.3, 1.0, 4.0, 50.0):                                  # df = 3 has a closed form too
        exact = 0.5 + (x / (math.sqrt(3) * (1 + x * x / 3)) + math.atan(x / math.sqrt(3))) / math.pi
        assert student_t_cdf(x, 3) == pytest.approx(exact, abs=1e-12)


def test_mean_and_interval_by_hand():
    mean, sd, low, high = mean_interval([0.2, 0.4, 0.9])
    # mean 0.5; sd = sqrt((0.09 + 0.01 + 0.16) / 2) = sqrt(0.13); t(0.975, 2) = 4.302653
    assert mean == pytest.approx(0.5) and sd == pytest.approx(math.sqrt(0.13))
    half = 4.302652729749464 * math.sqrt(0.13) / math.sqrt(3)
    assert (low, high) == pytest.approx((0.5 - half, 0.5 + half))
    assert mean_interval([7.0])[0] == 7.0 and math.isnan(mean_interval([7.0])[2])


def test_wilson_interval_by_hand():
    # 8 of 10: p = 0.8, z = 1.959964; (0.8 + 0.19208 -+ 1.959964 * sqrt(0.016 + 0.0009604)) / 1.384146
    assert wilson_interval(8, 10) == pytest.approx((0.49016, 0.94332), abs=1e-5)
    low, high = wilson_interval(0, 10)
    assert low == 0.0 and high == pytest.approx(0.27753, abs=1e-5)       # inside [0, 1], unlike p +- 1.96 se
    assert wilson_interval(10, 10) == pytest.approx((0.72247, 1.0), abs=1e-5)
    with pytest.raises(navmem.NavmemError, match="successes = 11 is out of range"):
        wilson_interval(11, 10)


def test_bootstrap_interval_stays_inside_the_values_and_is_seeded():
    values = [0.0, 1.0, 1.0, 0.0, 1.0, 0.9]
    low, high = bootstrap_interval(values, seed=3)
    assert 0.0 <= low < np.mean(values) < high <= 1.0
    assert bootstrap_interval(values, seed=3) == (low, high)
    assert bootstrap_interval([0.4] * 5) == (0.4, 0.4)
    # the mean of a resample of n values, n = 2: {0, 0.5, 1} with chances 1/4, 1/2, 1/4
    assert bootstrap_interval([0.0, 1.0], resamples=4000) == (0.0, 1.0)
    assert bootstrap_interval([0.0, 1.0], resamples=4000, confidence=0.4) == (0.5, 0.5)


def test_the_confusion_matrix_counts_by_hand():
    C = confusion_matrix([0, 0, 1, 2, 2, 2], [0, 1, 1, 2, 0, 2], 3)
    assert C.tolist() == [[1, 1, 0], [0, 1, 0], [1, 0, 2]] and C.dtype == np.int64
