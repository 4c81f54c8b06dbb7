"""Synthetic fields shared by the analysis tests."""

import numpy as np

DENSE, VOID = 0.45, 0.98


def rotation(rng):
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    return q * np.sign(np.diag(r))


def paint_ellipsoid(eps, grid, centre, radii, axes):
    """Set eps = VOID inside the (periodic) ellipsoid x^T A x <= 1, A = R diag(1/r^2) R^T."""
    mesh = np.meshgrid(*[grid.centres(a) for a in range(3)], indexing="ij")
    p = np.stack(mesh, axis=-1) - centre
    p = grid.minimum_image(p)
    active = [a for a in range(3) if grid.cells[a] > 1]
    r = np.asarray(radii, dtype=float)
    local = p[..., active] @ axes  # coordinates along the principal axes
    inside = ((local / r) ** 2).sum(axis=-1) <= 1.0
    eps[inside] = VOID
