"""Bed height (§5.2, Fig. 9): the height below which 99 % of the particles lie."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: Fraction of the particles below the bed height (§5.2).
DEFAULT_FRACTION = 0.99


def bed_height(positions: np.ndarray, bottom: float = 0.0, fraction: float = DEFAULT_FRACTION) -> float:
    """Smallest h such that at least ``fraction`` of the particles have x - bottom <= h  [m].

    The empirical quantile with the inverted-CDF rule, so that the value is a particle height
    and 'at least 99 % below' holds exactly for any particle count.
    """
    x = np.asarray(positions)[:, 0] - bottom
    if x.size == 0:
        return float("nan")
    return float(np.quantile(x, fraction, method="inverted_cdf"))


@dataclass
class BedHeightSeries:
    """Time series of the bed height with its mean, minimum and maximum after a start time."""

    fraction: float = DEFAULT_FRACTION
    bottom: float = 0.0
    times: list = field(default_factory=list)
    heights: list = field(default_factory=list)

    def add(self, time: float, positions: np.ndarray) -> float:
        return self.add_height(time, bed_height(positions, self.bottom, self.fraction))

    def add_height(self, time: float, height: float) -> float:
        """Record a bed height found elsewhere (over every rank's particles, for instance)."""
        self.times.append(float(time))
        self.heights.append(float(height))
        return float(height)

    def summary(self, start_time: float = -np.inf) -> dict:
        t = np.asarray(self.times)
        h = np.asarray(self.heights)[t >= start_time] if t.size else np.asarray([])
        if h.size == 0:
            return {"mean": np.nan, "min": np.nan, "max": np.nan, "std": np.nan, "samples": 0}
        return {"mean": float(h.mean()), "min": float(h.min()), "max": float(h.max()),
                "std": float(h.std()), "samples": int(h.size)}
