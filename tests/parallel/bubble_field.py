"""A gas volume fraction field with two bubbles: one across the middle of the lateral direction
(where two blocks meet) and one across the periodic seam; 0.4 elsewhere, 1 inside."""

import numpy as np


def synthetic_field(cells):
    nx, ny, nz = cells
    x, y = np.meshgrid(np.arange(nx) + 0.5, np.arange(ny) + 0.5, indexing="ij")
    eps = np.full((nx, ny), 0.4)
    eps[(x - 0.3 * nx) ** 2 + (y - 0.5 * ny) ** 2 < (0.15 * nx) ** 2] = 1.0  # across the middle
    seam = np.minimum(y, ny - y)  # distance to the periodic seam at y = 0
    eps[(x - 0.6 * nx) ** 2 + seam ** 2 < (0.1 * nx) ** 2] = 1.0
    return np.repeat(eps[:, :, None], nz, axis=2)
