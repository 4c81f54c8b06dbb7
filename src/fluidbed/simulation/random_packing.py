"""Random initial packing (``particles.initial.kind = 'random'``): non-overlapping centres placed
at random in the bed region [0, H0] of the box, largest particles first, so that a size
distribution reaches a denser start than a lattice sized for its largest particle.

Random sequential addition: each round proposes a position for every particle still waiting,
keeps those clear of every placed particle and of the earlier proposals of the round (centres
at least r_a + r_b + lambda apart, out of each other's force range, and r from each wall), and
proposes again for the rest, one tier of sizes at a time (the largest first). Such sequential addition jams: near a solid fraction of 0.38 for spheres of one size in an
unbounded box, lower in a walled one with the force range kept clear (measured in the demo-3d
box, 4 mm deep: one size stalls just below 0.25; a 2:1 bidisperse bed by mass reaches 0.29,
5,908 particles in 2.3 s, and stalls just below 0.30). The case allows at most 0.3
(case/resolve.py); past a stall the placement stops with an error naming the solid fraction.
A denser bed settles under gravity in the run's first moments.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree

from ..case import Case, CaseError

# Proposals per particle before the placement gives up (the solid fraction is then too high
# for the region and the sizes).
MAX_PROPOSALS = 1000
# Placed neighbours each proposal is checked against in one query (more within reach: all).
NEAREST = 16
# Sizes placed together: those within this ratio of the largest still waiting.
TIER_RATIO = 0.8


def _bounds(case: Case, radius: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-particle lower and upper centre coordinates: out of the force range of the bottom,
    of each wall and of the bed height (r + lambda); the whole edge along a periodic direction;
    the layer's middle in 2-D."""
    length = np.asarray(case.box_length, dtype=float)
    height = case.particles.initial.height
    clear = radius + case.particles.force_range  # a wall's force acts from r + lambda
    lo = np.zeros((len(radius), 3))
    hi = np.tile(length, (len(radius), 1))
    lo[:, 0], hi[:, 0] = clear, height - clear
    for axis in (1, 2):
        if not case.periodic[axis]:
            lo[:, axis], hi[:, axis] = clear, length[axis] - clear
    if case.dimension == 2:
        lo[:, 2] = hi[:, 2] = 0.5 * length[2]
    return lo, hi


def _tree(points: np.ndarray, length: np.ndarray, periodic: np.ndarray) -> cKDTree:
    """A k-d tree of centres: periodic directions wrap, walled ones are padded so that no
    image comes near."""
    return cKDTree(_wrapped(points, length, periodic), boxsize=np.where(periodic, length, 4.0 * length))


def _wrapped(points: np.ndarray, length: np.ndarray, periodic: np.ndarray) -> np.ndarray:
    return np.where(periodic, np.mod(points, length), points)


def _separation(delta: np.ndarray, length: np.ndarray, periodic: np.ndarray) -> np.ndarray:
    """|delta| of centre differences (rows), to the nearest periodic image."""
    return np.linalg.norm(delta - np.where(periodic, length * np.round(delta / length), 0.0), axis=1)


def _clear(candidate: np.ndarray, radius: np.ndarray, placed: np.ndarray, placed_radius: np.ndarray,
           reach: float, length: np.ndarray, periodic: np.ndarray) -> np.ndarray:
    """Which candidates are at least r_a + r_b + reach from every placed centre: the NEAREST
    placed centres of each, in one vectorised query; a candidate with that many within reach
    (there may be more) is checked against all of them."""
    if len(placed) == 0:
        return np.ones(len(candidate), dtype=bool)
    tree = _tree(placed, length, periodic)
    query = _wrapped(candidate, length, periodic)
    bound = radius.max() + placed_radius.max() + reach
    k = min(NEAREST, len(placed))
    distance, index = tree.query(query, k=k, distance_upper_bound=bound)
    distance, index = distance.reshape(len(candidate), k), index.reshape(len(candidate), k)
    found = np.isfinite(distance)
    partner_radius = placed_radius[np.where(found, index, 0)]
    ok = np.all(~found | (distance >= radius[:, None] + partner_radius + reach), axis=1)
    for i in np.flatnonzero(ok & found[:, -1]):
        near = tree.query_ball_point(query[i], radius[i] + placed_radius.max() + reach)
        separation = _separation(placed[near] - candidate[i], length, periodic)
        ok[i] = bool(np.all(separation >= radius[i] + placed_radius[near] + reach))
    return ok


def _clear_of_each_other(candidate: np.ndarray, radius: np.ndarray, reach: float, length: np.ndarray,
                         periodic: np.ndarray) -> np.ndarray:
    """Which candidates no earlier candidate of the round overlaps."""
    pairs = _tree(candidate, length, periodic).query_pairs(2.0 * radius.max() + reach, output_type="ndarray")
    ok = np.ones(len(candidate), dtype=bool)
    if len(pairs):
        separation = _separation(candidate[pairs[:, 0]] - candidate[pairs[:, 1]], length, periodic)
        close = separation < radius[pairs[:, 0]] + radius[pairs[:, 1]] + reach
        ok[np.maximum(pairs[close, 0], pairs[close, 1])] = False
    return ok


def random_positions(case: Case, diameter: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Centres for particles of these diameters (any order), placed largest first."""
    radius = 0.5 * np.asarray(diameter, dtype=float)
    length = np.asarray(case.box_length, dtype=float)
    periodic = np.asarray(case.periodic, dtype=bool)
    reach = case.particles.force_range
    lo, hi = _bounds(case, radius)
    if np.any(hi < lo):
        raise CaseError("particles.initial.height", case.particles.initial.height,
                        f"must hold the largest particle and its force range ({2 * (radius.max() + reach):.6g} m) "
                        "for a random packing")
    position = np.empty((len(radius), 3))
    waiting = np.argsort(-radius, kind="stable")
    placed: list[int] = []
    proposals, top = 0, math.inf
    while len(waiting):
        if radius[waiting[0]] != top:  # a new tier: its particles count their proposals afresh
            proposals, top = 0, radius[waiting[0]]
        proposals += 1
        if proposals > MAX_PROPOSALS:
            raise CaseError("particles.initial.solid_fraction", case.particles.initial.solid_fraction,
                            f"is too dense for a random packing of these sizes: {len(placed)} of {len(radius)} "
                            f"particles placed after {MAX_PROPOSALS} proposals each (lower it or raise "
                            "particles.initial.height)")
        # a tier of the largest waiting sizes at a time: smaller ones would fill the holes first
        tier = waiting[radius[waiting] >= TIER_RATIO * radius[waiting[0]]]
        candidate = lo[tier] + rng.uniform(0.0, 1.0, (len(tier), 3)) * (hi[tier] - lo[tier])
        ok = _clear(candidate, radius[tier], position[placed], radius[placed], reach, length, periodic)
        ok &= _clear_of_each_other(candidate, radius[tier], reach, length, periodic)
        position[tier[ok]] = candidate[ok]
        placed.extend(tier[ok].tolist())
        waiting = np.concatenate([tier[~ok], waiting[len(tier):]])
    return position
