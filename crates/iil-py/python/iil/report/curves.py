"""Curves over runs: per-episode series of several runs aligned by episode, smoothed, and
summarised as mean ± standard deviation at each episode (over the runs that reached it)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Band:
    """Mean ± spread at each episode: `episode` from 1, `mean`, `std` (the population
    standard deviation, 0 for one run), `runs`, how many runs reached that episode, and the
    shade `low`..`high`: mean ± std clipped to the smallest and largest value any run had at
    that episode (the std of returns capped at a limit would otherwise shade past it)."""

    episode: npt.NDArray[np.int64]
    mean: FloatArray
    std: FloatArray
    runs: npt.NDArray[np.int64]
    low: FloatArray
    high: FloatArray


def aligned(series: Sequence[FloatArray]) -> FloatArray:
    """The series as rows of one matrix, NaN after a series' end (a run cut short)."""
    width = max((len(s) for s in series), default=0)
    out = np.full((len(series), width), np.nan)
    for row, s in zip(out, series):
        row[: len(s)] = s
    return out


def smooth(series: FloatArray, window: int) -> FloatArray:
    """The trailing moving average of `series` over `window` points (fewer at the start)."""
    if window < 1:
        raise ValueError(f"smoothing window must be >= 1, got {window}")
    sums = np.cumsum(np.insert(np.asarray(series, dtype=np.float64), 0, 0.0))
    n = np.arange(1, len(series) + 1)
    lo = np.maximum(n - window, 0)
    return np.asarray((sums[n] - sums[lo]) / (n - lo), dtype=np.float64)


def band(series: Sequence[FloatArray], window: int = 1) -> Band:
    """Mean ± standard deviation over the runs' series, each smoothed over `window` first."""
    matrix = aligned([smooth(s, window) for s in series])
    runs = np.sum(~np.isnan(matrix), axis=0)
    mean = np.nanmean(matrix, axis=0)
    std = np.nanstd(matrix, axis=0)
    low = np.maximum(mean - std, np.nanmin(matrix, axis=0))
    high = np.minimum(mean + std, np.nanmax(matrix, axis=0))
    return Band(np.arange(1, matrix.shape[1] + 1), mean, std, runs.astype(np.int64), low, high)
