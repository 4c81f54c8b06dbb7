"""Statistics over every rank's particles without gathering them: the bed height (§5.2) as an
exact order statistic from a histogram of all ranks' heights and the few values of the one bin
that holds it."""

from __future__ import annotations

import math

import numpy as np

from ..analysis.bed_height import DEFAULT_FRACTION
from .ranks import Ranks

HISTOGRAM_BINS = 4096


def quantile_inverted_cdf(ranks: Ranks, values: np.ndarray, fraction: float) -> float:
    """numpy's quantile(all ranks' values, fraction, method='inverted_cdf'): the k-th smallest
    value, k = ceil(fraction n) (at least 1), the same number as on one process."""
    values = np.asarray(values, dtype=float)
    if not ranks.several:
        return float(np.quantile(values, fraction, method="inverted_cdf")) if values.size else float("nan")
    count = ranks.total(values.size)
    if count == 0:
        return float("nan")
    k = max(1, math.ceil(fraction * count))  # 1-based rank of the order statistic
    lo = ranks.comm.allreduce(float(values.min()) if values.size else math.inf, op=_mpi_op("MIN"))
    hi = ranks.comm.allreduce(float(values.max()) if values.size else -math.inf, op=_mpi_op("MAX"))
    if hi == lo:
        return lo
    scale = HISTOGRAM_BINS / (hi - lo)
    bins = np.clip(np.floor((values - lo) * scale).astype(np.int64), 0, HISTOGRAM_BINS - 1)
    counts = ranks.total(np.bincount(bins, minlength=HISTOGRAM_BINS))
    cumulative = np.cumsum(counts)
    b = int(np.searchsorted(cumulative, k))  # first bin whose cumulative count reaches k
    before = int(cumulative[b - 1]) if b > 0 else 0
    inside = np.sort(np.concatenate(ranks.comm.allgather(values[bins == b])))
    return float(inside[k - before - 1])


def ranks_bed_height(ranks: Ranks, heights: np.ndarray, fraction: float = DEFAULT_FRACTION) -> float:
    """Bed height of every rank's particles (analysis.bed_height with bottom 0)."""
    return quantile_inverted_cdf(ranks, heights, fraction)


def _mpi_op(name: str):
    from mpi4py import MPI

    return getattr(MPI, name)
