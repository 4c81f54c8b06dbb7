"""Bubble identification and shape (§5.4.1, Eqs. 24-32).

1. A cell belongs to a bubble when eps_f > cut-off (Eq. 24, 0.85 by default).
2. Face-connected regions are labelled with ``scipy.ndimage.label`` on the box as stored.
3. Periodic joins: for every periodic axis with more than one cell, the labels on its first and
   last layers are compared; each pair of labels met face to face across the boundary is an
   edge of a graph whose nodes are the labels, and ``scipy.sparse.csgraph.connected_components``
   gives every label its region. This is the paper's synchronisation step, done once.
4. Regions touching the top layer of the box are connected to the freeboard and are not bubbles
   (§5.4.1); optionally, so are regions reaching above a given height.
5. Unwrapping: a connected region on a periodic axis projects to an arc of the circle of
   lateral indices, so it leaves a single gap; cells before the gap are shifted by one period so
   that the region is contiguous. A region with no gap wraps all the way round (a lateral band):
   its centre along that axis is the circular mean and its extent is the period.
6. Per region (vectorised with ``numpy.bincount``): volume (Eq. 25), centre of gravity (Eq. 26),
   inertia tensor about the centre (Eq. 27) including each cell's own moment dx^2/12 (the exact
   tensor of the union of cells), principal axes with ``numpy.linalg.eigh``, equivalent ellipsoid
   radii (corrected Eqs. 28-30: a = sqrt(5 (I2 + I3 - I1) / (2 V)) and cyclically, I1 <= I2 <= I3
   so that a >= b >= c), D_e, extents, aspect ratio and eccentricities (Eqs. 31-32).

2-D beds (one cell along an axis) are planar: 'volume' is then the area, the inertia tensor is
the lamina's, and the equivalent ellipse has a = 2 sqrt(I2 / A) (I2 the larger in-plane
principal moment, about the minor axis).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from .correlations import equivalent_diameter
from .grid import Grid

#: eps_f above which a cell is part of a bubble (Eq. 24, §5.4.1).
DEFAULT_CUTOFF = 0.85


@dataclass
class BubbleSet:
    """The bubbles found in one field; every array has one row per bubble."""

    dimension: int
    time: float
    measure: np.ndarray  # area (2-D) or volume (3-D), Eq. 25  [m^2 or m^3]
    cell_count: np.ndarray
    centre: np.ndarray  # (n, 3) centre of gravity inside the box, Eq. 26
    inertia: np.ndarray  # (n, 3, 3) about the centre, Eq. 27
    principal_moments: np.ndarray  # (n, 3) ascending
    principal_axes: np.ndarray  # (n, 3, 3): column k is the axis of radii[:, k]
    radii: np.ndarray  # (n, 3) equivalent ellipsoid (ellipse) radii a >= b >= c (c = 0 in 2-D)
    equivalent_diameter: np.ndarray  # D_e: disk (2-D) or sphere (3-D) of the same measure
    extent: np.ndarray  # (n, 3) maximum extension along each axis
    aspect_ratio: np.ndarray  # max horizontal / max vertical extension (Busciglio)
    eccentricity_meridional: np.ndarray  # Eq. 31 (3-D; NaN in 2-D)
    eccentricity_equatorial: np.ndarray  # Eq. 32 (3-D; NaN in 2-D)
    wraps: np.ndarray  # (n, 3) bool: the region closes on itself along a periodic axis
    labels: np.ndarray | None = None  # cells: 0 outside bubbles, k + 1 in bubble k

    def __len__(self) -> int:
        return len(self.measure)

    def as_arrays(self) -> dict:
        out = {k: getattr(self, k) for k in (
            "measure", "cell_count", "centre", "radii", "equivalent_diameter", "extent",
            "aspect_ratio", "eccentricity_meridional", "eccentricity_equatorial")}
        out["principal_axes"] = self.principal_axes
        return out


def label_regions(mask: np.ndarray, periodic) -> tuple[np.ndarray, int]:
    """Face-connected labels of a boolean cell mask, joined across periodic boundaries.

    Returns (labels, count) with labels 1..count, 0 outside the mask.
    """
    structure = ndimage.generate_binary_structure(3, 1)
    labels, count = ndimage.label(mask, structure=structure)
    if count == 0:
        return labels, 0
    rows, cols = [], []
    for axis in range(3):
        if not periodic[axis] or mask.shape[axis] < 2:
            continue
        first = np.take(labels, 0, axis=axis)
        last = np.take(labels, -1, axis=axis)
        touching = (first > 0) & (last > 0)
        rows.append(first[touching])
        cols.append(last[touching])
    if rows:
        r = np.concatenate(rows)
        c = np.concatenate(cols)
        graph = coo_matrix((np.ones(len(r)), (r, c)), shape=(count + 1, count + 1))
        _, component = connected_components(graph, directed=False)
        # label 0 is never joined to anything, so its component is its own; renumber the
        # components of labels 1..count densely from 1
        _, dense = np.unique(component[1:], return_inverse=True)
        lookup = np.concatenate([[0], dense + 1])
        labels = lookup[labels]
        count = int(dense.max()) + 1
    return labels, count


def _unwrap_offsets(region, index, n, count):
    """Per-cell index shift (0 or n) making each region contiguous along one periodic axis.

    Returns (shift per cell, wraps per region). Only regions with cells on both boundary
    layers can cross the boundary; the occupancy of the axis is built for those alone.
    """
    crossing = np.intersect1d(region[index == 0], region[index == n - 1])
    first_after_gap = np.zeros(count, dtype=np.intp)
    wraps = np.zeros(count, dtype=bool)
    if crossing.size:
        row = np.full(count, -1)
        row[crossing] = np.arange(crossing.size)
        member = row[region] >= 0
        occupied = np.zeros((crossing.size, n), dtype=bool)
        occupied[row[region[member]], index[member]] = True
        for r, occ in zip(crossing, occupied):  # few regions; one numpy pass each
            empty = np.nonzero(~occ)[0]
            if empty.size == 0:
                wraps[r] = True
            else:
                # the single gap is the empty arc; the region starts right after its last index
                first_after_gap[r] = empty.max() + 1
    shift = np.where(index < first_after_gap[region], n, 0)
    return shift, wraps


def identify_bubbles(volume_fraction: np.ndarray, grid: Grid, cutoff: float = DEFAULT_CUTOFF,
                     exclude_top: bool = True, freeboard_height: float | None = None,
                     min_cells: int = 1, time: float = 0.0, keep_labels: bool = False) -> BubbleSet:
    """Identify the bubbles of one gas volume fraction field (cells,) and measure them.

    exclude_top: drop regions touching the top layer (connected to the freeboard).
    freeboard_height: also drop regions with any cell centre above this height (from the
    bottom), e.g. the current bed height. min_cells: drop regions with fewer cells.
    """
    eps = np.asarray(volume_fraction)
    if eps.shape != grid.cells:
        raise ValueError(f"identify_bubbles: field shape {eps.shape} != grid cells {grid.cells}")
    labels, count = label_regions(eps > cutoff, grid.periodic)
    d = grid.dimension
    idx = np.nonzero(labels)
    region = labels[idx] - 1
    cells_per_region = np.bincount(region, minlength=count)

    keep = cells_per_region >= min_cells
    if exclude_top:
        top = np.unique(region[idx[0] == grid.cells[0] - 1])
        keep[top] = False
    if freeboard_height is not None:
        above = (idx[0] + 0.5) * grid.spacing[0] > freeboard_height
        keep[np.unique(region[above])] = False
    new_id = np.full(count, -1)
    new_id[keep] = np.arange(int(keep.sum()))
    sel = keep[region]
    idx = tuple(i[sel] for i in idx)
    region = new_id[region[sel]]
    count = int(keep.sum())
    cells_per_region = np.bincount(region, minlength=count).astype(float)

    # unwrapped cell-centre coordinates
    position = np.empty((len(region), 3))
    wraps = np.zeros((count, 3), dtype=bool)
    for a in range(3):
        i = idx[a]
        if grid.periodic[a] and grid.cells[a] > 1 and count:
            shift, wraps[:, a] = _unwrap_offsets(region, i, grid.cells[a], count)
            i = i + shift
        position[:, a] = grid.lo[a] + (i + 0.5) * grid.spacing[a]

    def region_sum(w):
        return np.bincount(region, weights=w, minlength=count)

    centre = np.stack([region_sum(position[:, a]) for a in range(3)], axis=1) / np.maximum(
        cells_per_region, 1)[:, None]
    for a in range(3):  # lateral bands: circular mean along the axis they close on
        if wraps[:, a].any():
            theta = 2 * np.pi * (position[:, a] - grid.lo[a]) / grid.length[a]
            mean_angle = np.arctan2(region_sum(np.sin(theta)), region_sum(np.cos(theta)))
            circ = grid.lo[a] + np.mod(mean_angle, 2 * np.pi) / (2 * np.pi) * grid.length[a]
            centre[wraps[:, a], a] = circ[wraps[:, a]]
    rel = position - centre[region]
    for a in range(3):
        if wraps[:, a].any():
            rel[:, a] = grid.minimum_image(rel)[:, a]

    active = np.array([n > 1 for n in grid.cells])
    covariance = np.zeros((count, 3, 3))  # second central moments per unit measure
    for a in range(3):
        for b in range(a, 3):
            if active[a] and active[b]:
                m = region_sum(rel[:, a] * rel[:, b]) / np.maximum(cells_per_region, 1)
                covariance[:, a, b] = covariance[:, b, a] = m
        if active[a]:
            covariance[:, a, a] += grid.spacing[a] ** 2 / 12.0  # each cell's own moment
    measure = cells_per_region * grid.cell_measure
    trace = np.trace(covariance, axis1=1, axis2=2)
    inertia = measure[:, None, None] * (trace[:, None, None] * np.eye(3) - covariance)  # Eq. 27
    principal_moments, principal_axes = np.linalg.eigh(inertia) if count else (
        np.zeros((0, 3)), np.zeros((0, 3, 3)))

    safe = np.maximum(measure, np.finfo(float).tiny)[:, None]
    I1, I2, I3 = (principal_moments[:, k:k + 1] for k in range(3))
    if d == 3:
        # corrected Eqs. 28-30: the smallest moment belongs to the longest axis
        sums = np.concatenate([I2 + I3 - I1, I1 + I3 - I2, I1 + I2 - I3], axis=1)
        radii = np.sqrt(np.maximum(5.0 * sums / (2.0 * safe), 0.0))
    else:
        # planar lamina: principal moments (I_minor_axis, I_major_axis, I_polar) ascending;
        # for an ellipse I about the minor axis = A a^2 / 4
        radii = np.concatenate([2.0 * np.sqrt(np.maximum(I2 / safe, 0.0)),
                                2.0 * np.sqrt(np.maximum(I1 / safe, 0.0)),
                                np.zeros_like(I1)], axis=1)
        # eigh's third column is the polar axis (normal to the plane) only if its moment is
        # the largest, which holds for a lamina (I_polar = I1 + I2)
    order = np.argsort(-radii, axis=1, kind="stable")
    radii = np.take_along_axis(radii, order, axis=1)
    principal_axes = np.take_along_axis(principal_axes, order[:, None, :], axis=2)

    extent = np.zeros((count, 3))
    for a in range(3):
        if not active[a]:
            continue
        lo_ = np.full(count, np.inf)
        hi_ = np.full(count, -np.inf)
        np.minimum.at(lo_, region, position[:, a])
        np.maximum.at(hi_, region, position[:, a])
        extent[:, a] = np.where(wraps[:, a], grid.length[a], hi_ - lo_ + grid.spacing[a])
    lateral = [a for a in (1, 2) if active[a]]
    horizontal = extent[:, lateral].max(axis=1) if lateral else np.zeros(count)
    with np.errstate(invalid="ignore", divide="ignore"):
        aspect_ratio = horizontal / extent[:, 0]
        a_, b_, c_ = radii[:, 0], radii[:, 1], radii[:, 2]
        if d == 3:
            ecc_m = np.sqrt(np.maximum(a_**2 - c_**2, 0.0)) / a_  # Eq. 31
            ecc_e = np.sqrt(np.maximum(a_**2 - b_**2, 0.0)) / a_  # Eq. 32
        else:
            ecc_m = ecc_e = np.full(count, np.nan)

    out_labels = None
    if keep_labels:
        out_labels = np.zeros(grid.cells, dtype=np.int32)
        out_labels[idx] = region + 1
    return BubbleSet(
        dimension=d, time=float(time), measure=measure, cell_count=cells_per_region.astype(int),
        centre=grid.wrap(centre), inertia=inertia, principal_moments=principal_moments,
        principal_axes=principal_axes, radii=radii,
        equivalent_diameter=equivalent_diameter(measure, d), extent=extent,
        aspect_ratio=aspect_ratio, eccentricity_meridional=ecc_m,
        eccentricity_equatorial=ecc_e, wraps=wraps, labels=out_labels)
