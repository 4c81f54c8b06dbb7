"""Error bars of time averages from a run's correlated samples, by batch means: the samples after
the start of the statistics are cut into consecutive batches (10 by default), and the standard
error of the mean is the spread of the batch means over the square root of their number. This
holds when a batch is much longer than the flow's correlation time (a few bubble passages), which
the lag-one correlation of the batch means checks: near zero for independent batches.
"""

from __future__ import annotations

import numpy as np

DEFAULT_BATCHES = 10


def batch_mean(values, batches: int = DEFAULT_BATCHES) -> dict:
    """Mean of equally spaced samples and its batch-means standard error (NaN with fewer than
    2 samples per batch). The samples left over at the end (fewer than a batch) are kept in the
    mean and left out of the batches."""
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    size = len(values) // batches
    if size < 2:
        return {"mean": float(values.mean()) if len(values) else float("nan"), "error": float("nan"),
                "batches": 0, "lag1": float("nan")}
    means = values[:size * batches].reshape(batches, size).mean(axis=1)
    return {"mean": float(values.mean()), "error": float(means.std(ddof=1) / np.sqrt(batches)),
            "batches": batches, "lag1": lag_one_correlation(means)}


def batch_mean_in_time(times, values, start: float, end: float, batches: int = DEFAULT_BATCHES) -> dict:
    """Mean of values found at given times (events such as bubbles, several at one time or none)
    and its standard error from the means of equal time windows between start and end; windows
    without a value are left out."""
    times, values = np.asarray(times, dtype=float), np.asarray(values, dtype=float)
    inside = (times >= start) & (times <= end) & np.isfinite(values)
    times, values = times[inside], values[inside]
    if len(values) == 0 or not end > start:
        return {"mean": float("nan"), "error": float("nan"), "batches": 0, "lag1": float("nan")}
    window = np.minimum(((times - start) / (end - start) * batches).astype(int), batches - 1)
    counts = np.bincount(window, minlength=batches)
    sums = np.bincount(window, values, minlength=batches)
    means = sums[counts > 0] / counts[counts > 0]
    error = float(means.std(ddof=1) / np.sqrt(len(means))) if len(means) >= 2 else float("nan")
    return {"mean": float(values.mean()), "error": error, "batches": int(len(means)),
            "lag1": lag_one_correlation(means)}


def lag_one_correlation(means: np.ndarray) -> float:
    """Correlation of consecutive batch means: near 0 when the batches are independent."""
    means = np.asarray(means, dtype=float)
    if len(means) < 3 or np.ptp(means) == 0:
        return float("nan")
    d = means - means.mean()
    return float(np.sum(d[1:] * d[:-1]) / np.sum(d * d))
