"""Geometry of the gas grid as the analyses see it, and trilinear interpolation of cell data.

Axis 0 (x) is vertical; axes 1 and 2 are lateral. A 2-D case has one cell along axis 2.
Fields are cell-centred arrays of shape ``cells`` (scalars) or ``cells + (3,)`` (vectors).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Grid:
    lo: np.ndarray
    length: np.ndarray
    cells: tuple[int, int, int]
    #: periodicity per axis: the paper's sides are periodic, x (inflow/outflow) is not.
    periodic: tuple[bool, bool, bool] = (False, True, True)
    spacing: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        object.__setattr__(self, "lo", np.asarray(self.lo, dtype=float).reshape(3))
        object.__setattr__(self, "length", np.asarray(self.length, dtype=float).reshape(3))
        object.__setattr__(self, "cells", tuple(int(n) for n in np.asarray(self.cells).reshape(3)))
        object.__setattr__(self, "periodic", tuple(bool(p) for p in self.periodic))
        if self.periodic[0]:
            raise ValueError("grid: axis 0 (x, inflow/outflow) cannot be periodic")
        object.__setattr__(self, "spacing", self.length / np.asarray(self.cells, dtype=float))

    @classmethod
    def from_object(cls, grid, periodic=None) -> "Grid":
        """Build from anything with ``lo``, ``length``, ``cells`` (a sim's grid, an h5 attrs map)."""
        def get(key):  # mappings (h5py attrs, dicts) by key, other objects by attribute
            return grid[key] if hasattr(grid, "keys") else getattr(grid, key)

        if periodic is None:
            try:
                periodic = tuple(get("periodic"))
            except (AttributeError, KeyError, TypeError):
                periodic = (False, True, True)
        return cls(lo=get("lo"), length=get("length"), cells=get("cells"), periodic=periodic)

    @property
    def dimension(self) -> int:
        """2 when one axis has a single cell (the paper's 2-D beds), else 3."""
        return int(sum(n > 1 for n in self.cells))

    @property
    def active_axes(self) -> tuple[int, ...]:
        return tuple(a for a in range(3) if self.cells[a] > 1)

    @property
    def cell_volume(self) -> float:
        return float(np.prod(self.spacing))

    @property
    def cell_measure(self) -> float:
        """Area of a cell in 2-D (the bubble 'volume' of a planar bed), volume in 3-D."""
        return float(np.prod(self.spacing[list(self.active_axes)]))

    def centres(self, axis: int) -> np.ndarray:
        """Cell-centre coordinates along one axis."""
        return self.lo[axis] + (np.arange(self.cells[axis]) + 0.5) * self.spacing[axis]

    def minimum_image(self, displacement: np.ndarray) -> np.ndarray:
        """Shortest periodic image of displacement vectors (..., 3)."""
        d = np.array(displacement, dtype=float, copy=True)
        for a in range(3):
            if self.periodic[a]:
                d[..., a] -= self.length[a] * np.round(d[..., a] / self.length[a])
        return d

    def wrap(self, points: np.ndarray) -> np.ndarray:
        """Bring points back into the box along periodic axes."""
        p = np.array(points, dtype=float, copy=True)
        for a in range(3):
            if self.periodic[a]:
                p[..., a] = self.lo[a] + np.mod(p[..., a] - self.lo[a], self.length[a])
        return p


def interpolate(grid: Grid, field_values: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Trilinear interpolation of cell-centred data at points (n, 3), as the solver does (§3.2).

    Periodic axes wrap; along a non-periodic axis the value is held constant within half a
    cell of the boundary; an axis with one cell is constant.
    """
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    corner_index = []
    corner_weight = []
    for a in range(3):
        n = grid.cells[a]
        s = (points[:, a] - grid.lo[a]) / grid.spacing[a] - 0.5
        if n == 1:
            corner_index.append((np.zeros(len(points), dtype=np.intp),))
            corner_weight.append((np.ones(len(points)),))
            continue
        if grid.periodic[a]:
            f0 = np.floor(s)
            frac = s - f0
            i0 = np.mod(f0.astype(np.intp), n)
            i1 = np.mod(i0 + 1, n)
        else:
            s = np.clip(s, 0.0, n - 1.0)
            i0 = np.minimum(np.floor(s).astype(np.intp), n - 2)
            frac = s - i0
            i1 = i0 + 1
        corner_index.append((i0, i1))
        corner_weight.append((1.0 - frac, frac))
    return corner_sum(np.asarray(field_values), corner_index, corner_weight)


def corner_sum(values: np.ndarray, corner_index, corner_weight) -> np.ndarray:
    """Sum over the corners of weight * value: corner_index and corner_weight hold, per axis,
    the (low, high) cell index and weight of each point, or only the low one along an axis of
    one cell (weight 1: the high corner's weight 0 would add nothing)."""
    nx, ny, nz = values.shape[:3]
    rows = values.reshape((nx * ny * nz, -1))  # a cell's components side by side
    out = np.zeros((len(corner_weight[0][0]), rows.shape[1]))
    for cx in range(len(corner_index[0])):
        for cy in range(len(corner_index[1])):
            line = corner_index[0][cx] * ny + corner_index[1][cy]
            for cz in range(len(corner_index[2])):
                w = corner_weight[0][cx] * corner_weight[1][cy] * corner_weight[2][cz]
                out += w[:, None] * np.take(rows, line * nz + corner_index[2][cz], axis=0)
    return out.reshape((len(out),) + values.shape[3:])
