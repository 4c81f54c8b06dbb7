"""Synthetic fields shared by the analysis tests, painted with plain numpy (cell centres and
periodic images computed here, not with the package's grid helpers)."""

import numpy as np

DENSE, VOID = 0.45, 0.98


def rotation(rng):
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    return q * np.sign(np.diag(r))


def cell_centres(grid):
    """(n0, n1, n2, 3) cell-centre coordinates lo + (i + 1/2) length / cells."""
    axes = [grid.lo[a] + (np.arange(grid.cells[a]) + 0.5) * (grid.length[a] / grid.cells[a]) for a in range(3)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)


def periodic_difference(d, grid):
    """The shortest image of displacements d (..., 3) along the grid's periodic axes."""
    d = np.array(d, dtype=float)
    length = np.asarray(grid.length, dtype=float)
    periodic = np.asarray(grid.periodic, dtype=bool)
    return d - periodic * length * np.round(d / length)


def paint_ellipsoid(eps, grid, centre, radii, axes):
    """Set eps = VOID in the cells whose centre lies in the (periodic) ellipsoid x^T A x <= 1,
    A = R diag(1/r^2) R^T; in 2-D (one cell along z) the ellipse in the x-y plane."""
    p = periodic_difference(cell_centres(grid) - np.asarray(centre, dtype=float), grid)
    active = [a for a in range(3) if grid.cells[a] > 1]
    local = p[..., active] @ axes  # coordinates along the principal axes
    inside = ((local / np.asarray(radii, dtype=float)) ** 2).sum(axis=-1) <= 1.0
    eps[inside] = VOID
