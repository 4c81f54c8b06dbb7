"""Pairs of particle centres closer than a reach, periodic images included: the search behind
the input check (coincident particles) and the failure message (the deepest contact)."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree


def pairs_within(position, reach: float, lo, length, periodic) -> tuple[np.ndarray, np.ndarray]:
    """(pairs (m, 2) with i < j, their centre distances (m,)) of the centres closer than reach.
    A periodic axis wraps at its length; a walled one is shifted to its smallest coordinate and
    padded so that no image comes near, so centres may lie outside the box (after a failed
    step)."""
    x = np.asarray(position, dtype=float)
    periodic = np.asarray(periodic, dtype=bool)
    lo, length = np.asarray(lo, dtype=float), np.asarray(length, dtype=float)
    wrapped = np.mod(x - lo, length)
    wrapped = np.where(wrapped >= length, 0.0, wrapped)  # a rounding up to the length itself
    points = np.where(periodic, wrapped, x - x.min(axis=0))
    boxsize = np.where(periodic, length, np.ptp(x, axis=0) + 4.0 * reach)
    pairs = cKDTree(points, boxsize=boxsize).query_pairs(reach, output_type="ndarray")
    delta = points[pairs[:, 0]] - points[pairs[:, 1]]
    delta -= np.where(periodic, length * np.round(delta / length), 0.0)
    return pairs, np.linalg.norm(delta, axis=1)
