"""navmem_lab.stats: the statistics of the lab, each a short function with its formula.

Intervals of a mean over seeds or of a success rate: mean_interval() (mean ± Student's t · sd / sqrt(n),
with student_t_cdf and student_t_quantile computed here, no SciPy), bootstrap_interval() (a seeded
percentile bootstrap, which stays inside [0, 1] for rates), wilson_interval() (one success rate of n
tests, its z from the standard library's NormalDist). confusion_matrix() counts (true, read) pairs.
sweeps, curves, experiments, localisation and training use them.

Uses from navmem.py: NavmemError and its range checks (nothing of the paper's system).
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Sequence

import numpy as np

from navmem import NavmemError, check_range


def wilson_interval(successes: int, n: int, confidence: float = 0.95) -> tuple:
    """The Wilson score interval of a success rate p = successes / n (it stays inside [0, 1]):

        (p + z²/2n ± z·sqrt(p(1 - p)/n + z²/4n²)) / (1 + z²/n),  z the normal quantile (1.96 at 95%).
    """
    check_range("wilson_interval", "n", n, 1, None, integer=True)
    check_range("wilson_interval", "successes", successes, 0, n, integer=True)
    check_range("wilson_interval", "confidence", confidence, 0.0, 1.0, low_open=True, high_open=True)
    z = statistics.NormalDist().inv_cdf((1 + confidence) / 2)
    p = successes / n
    centre = p + z * z / (2 * n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    scale = 1 + z * z / n
    low, high = (centre - half) / scale, (centre + half) / scale
    return (0.0 if successes == 0 else max(0.0, low)), (1.0 if successes == n else min(1.0, high))   # exact ends


def student_t_cdf(x: float, df: int) -> float:
    """P(T <= x) for Student's t with df degrees of freedom, x >= 0: the integral of its density

        f(t) = Γ((df+1)/2) / (sqrt(df π) Γ(df/2)) · (1 + t²/df)^(-(df+1)/2)

    from -inf to x. With t = sqrt(df) tan u it is 1/2 plus Γ((df+1)/2) / (sqrt(π) Γ(df/2))
    times the integral of cos(u)^(df-1) from 0 to atan(x / sqrt(df)): a smooth, bounded
    integrand on a finite range, which Simpson's rule on 2000 intervals gets to about 1e-12.
    """
    n, end = 2000, math.atan(x / math.sqrt(df))
    u = np.linspace(0.0, end, n + 1)
    weights = np.ones(n + 1)
    weights[1:-1:2], weights[2:-1:2] = 4.0, 2.0
    integral = float(np.dot(weights, np.cos(u) ** (df - 1))) * (end / n) / 3.0
    scale = math.exp(math.lgamma((df + 1) / 2) - math.lgamma(df / 2)) / math.sqrt(math.pi)
    return 0.5 + scale * integral


def student_t_quantile(p: float, df: int) -> float:
    """The x with P(T <= x) = p for Student's t (1/2 <= p < 1), by bisection on student_t_cdf.

    t(0.975, df) is the factor of a 95% interval: 12.706 for 1 degree of freedom, 2.776 for 4,
    2.262 for 9, tending to the normal's 1.960.
    """
    check_range("student_t_quantile", "p", p, 0.5, 1.0, high_open=True)
    check_range("student_t_quantile", "df", df, 1, None, integer=True)
    low, high = 0.0, 1.0
    while student_t_cdf(high, df) < p:
        low, high = high, 2 * high
    for _ in range(60):
        mid = (low + high) / 2
        low, high = (mid, high) if student_t_cdf(mid, df) < p else (low, mid)
    return (low + high) / 2


def mean_interval(values: Sequence[float], confidence: float = 0.95) -> tuple:
    """(mean, sd, low, high) of a sample: sd with n - 1, the interval mean ± t(1 - (1-c)/2, n-1) · sd / sqrt(n).

    With one value there is no spread to measure: sd and the interval are nan.
    """
    check_range("mean_interval", "confidence", confidence, 0.0, 1.0, low_open=True, high_open=True)
    values = [float(v) for v in values]
    if not values:
        raise NavmemError("mean_interval: no values")
    mean = statistics.fmean(values)
    if len(values) < 2:
        return mean, math.nan, math.nan, math.nan
    sd = statistics.stdev(values)
    half = student_t_quantile((1 + confidence) / 2, len(values) - 1) * sd / math.sqrt(len(values))
    return mean, sd, mean - half, mean + half


def bootstrap_interval(values: Sequence[float], seed: int = 0, resamples: int = 2000,
                       confidence: float = 0.95, statistic=np.mean) -> tuple:
    """A percentile bootstrap interval of ``statistic`` (the mean) over ``values`` (one per seed):
    ``resamples`` resamples of the seeds with replacement, drawn from np.random.default_rng(seed),
    and the (1 - c)/2 and (1 + c)/2 quantiles of the statistic over them. The interval of a mean of
    rates in [0, 1] stays in [0, 1]. With one value it is that value."""
    check_range("bootstrap_interval", "resamples", resamples, 1, 10_000_000, integer=True)
    check_range("bootstrap_interval", "confidence", confidence, 0.0, 1.0, low_open=True, high_open=True)
    values = np.asarray(values, dtype=float)
    if values.size == 0:
        raise NavmemError("bootstrap_interval: no values")
    pick = np.random.default_rng(seed).integers(values.size, size=(resamples, values.size))
    stats = np.array([statistic(values[k]) for k in pick]) if statistic is not np.mean else values[pick].mean(axis=1)
    return (float(np.quantile(stats, (1 - confidence) / 2)), float(np.quantile(stats, (1 + confidence) / 2)))


def confusion_matrix(true, predicted, n: int) -> np.ndarray:
    """C[i, j] = number of views of class i classified as j, (n, n)."""
    c = np.zeros((n, n), np.int64)
    np.add.at(c, (np.asarray(true), np.asarray(predicted)), 1)
    return c
