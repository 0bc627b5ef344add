"""Aggregate statistics of training runs and evaluation episodes, as deep-RL papers report them.

Follows Agarwal et al., "Deep Reinforcement Learning at the Edge of the Statistical Precipice"
(NeurIPS 2021): the interquartile mean (IQM) over runs, with 95 % stratified-bootstrap
percentile intervals (runs resampled independently within each task), and paired differences
with bootstrap intervals. Built on :func:`scipy.stats.bootstrap`; the ``rliable`` package
implements the same estimators but its ``arch`` dependency does not import with pandas 3.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass

import numpy as np
from scipy import stats

__all__ = ["Interval", "iqm", "iqm_interval", "mean_interval", "paired_difference"]


@dataclass(frozen=True)
class Interval:
    """A point estimate with a two-sided bootstrap confidence interval.

    Attributes
    ----------
    point : float
        The statistic on the observed data.
    low, high : float
        Percentile-bootstrap bounds (equal to ``point`` when there is a single value).
    confidence : float
        Confidence level of ``[low, high]``.
    n : int
        Number of values the statistic was computed on.
    """

    point: float
    low: float
    high: float
    confidence: float
    n: int

    def as_dict(self) -> dict[str, float]:
        return asdict(self)

    def __str__(self) -> str:
        return f"{self.point:.4g} [{self.low:.4g}, {self.high:.4g}]"


def iqm(x: np.ndarray | Sequence[float], axis: int | None = None) -> float | np.ndarray:
    """Interquartile mean: the mean of the middle 50 % of the values (``scipy.stats.trim_mean(x, 0.25)``)."""
    a = np.asarray(x, dtype=float)
    if axis is None:
        return float(stats.trim_mean(a.ravel(), 0.25))
    return stats.trim_mean(a, 0.25, axis=axis)


def _strata(scores: np.ndarray | Sequence[float]) -> list[np.ndarray]:
    a = np.asarray(scores, dtype=float)
    if a.ndim == 1:
        a = a[:, None]
    if a.ndim != 2 or a.shape[0] == 0 or a.shape[1] == 0:
        raise ValueError(f"scores must be a non-empty (runs,) or (runs, tasks) array, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError("scores must be finite")
    return [a[:, j] for j in range(a.shape[1])]


def _interval(
    samples: list[np.ndarray],
    statistic: Callable[..., float | np.ndarray],
    confidence: float,
    n_resamples: int,
    seed: int,
) -> Interval:
    point = float(statistic(*samples))
    n = int(sum(s.size for s in samples))
    if all(s.size < 2 for s in samples) or all(np.ptp(s) == 0.0 for s in samples):
        return Interval(point, point, point, confidence, n)
    res = stats.bootstrap(
        tuple(samples),
        statistic,
        n_resamples=n_resamples,
        confidence_level=confidence,
        method="percentile",
        vectorized=True,
        paired=False,
        rng=np.random.default_rng(seed),
    )
    ci = res.confidence_interval
    return Interval(point, float(ci.low), float(ci.high), confidence, n)


def iqm_interval(
    scores: np.ndarray | Sequence[float],
    confidence: float = 0.95,
    n_resamples: int = 5000,
    seed: int = 0,
) -> Interval:
    """IQM over runs with a stratified-bootstrap interval.

    Parameters
    ----------
    scores : array, shape (runs,) or (runs, tasks)
        One score per training run (and task). With several tasks the runs are resampled
        independently within each task (stratified bootstrap) and the IQM pools all tasks.
    confidence, n_resamples, seed
        Interval level, bootstrap resamples, and the seed that makes the interval reproducible.
    """
    samples = _strata(scores)

    def pooled_iqm(*cols: np.ndarray, axis: int = -1) -> np.ndarray:
        return stats.trim_mean(np.concatenate(cols, axis=axis), 0.25, axis=axis)

    return _interval(samples, pooled_iqm, confidence, n_resamples, seed)


def mean_interval(
    values: np.ndarray | Sequence[float], confidence: float = 0.95, n_resamples: int = 5000, seed: int = 0
) -> Interval:
    """Mean of ``values`` (e.g. one score per evaluation episode) with a bootstrap interval."""
    samples = _strata(values)
    if len(samples) != 1:
        raise ValueError("mean_interval takes a one-dimensional array")
    return _interval(samples, lambda x, axis=-1: np.mean(x, axis=axis), confidence, n_resamples, seed)


def paired_difference(
    a: np.ndarray | Sequence[float],
    b: np.ndarray | Sequence[float],
    confidence: float = 0.95,
    n_resamples: int = 5000,
    seed: int = 0,
) -> tuple[Interval, float]:
    """Mean of ``a - b`` over paired items (the same episodes or seeds) with its bootstrap interval.

    Returns
    -------
    (Interval, float)
        The mean paired difference with its interval, and the fraction of items where ``a > b``
        (ties count one half).
    """
    x = np.asarray(a, dtype=float)
    y = np.asarray(b, dtype=float)
    if x.shape != y.shape or x.ndim != 1:
        raise ValueError(f"paired samples must be one-dimensional with equal lengths, got {x.shape} and {y.shape}")
    d = x - y
    wins = float((np.sum(d > 0) + 0.5 * np.sum(d == 0)) / d.size) if d.size else float("nan")
    return mean_interval(d, confidence, n_resamples, seed), wins
