"""What an on-the-fly analysis (§5) reads of its rank's share of a run, and the few collective
steps it takes, so that each analysis is written once for one process and for many:
- the rank's block of a cell field with one ghost layer (the halo exchange of the gas solver's
  decomposition, cpp/core/block_halo.hpp), and trilinear interpolation in it (§3.2) at the
  rank's own particles, tracers and bubble centres;
- the rank owning a point (the block holding it), and moving rows to their owners (rows are
  gathered onto rank 0 by Ranks.gather_rows);
- sums onto rank 0, maxima and order statistics over every rank;
- a field gathered whole onto rank 0 (bubble labelling).

Nothing per particle leaves its rank: profiles are reduced as sums per layer, the bed height as
an order statistic (reductions.py), tracers migrate between blocks. On one process the block is
the whole grid, its ghosts are the periodic images (or the edge cells at a wall) and every step
is local: the numbers are those of the whole-grid functions of fluidbed.analysis.grid."""

from __future__ import annotations

import numpy as np

from .. import _core
from ..analysis.grid import corner_sum
from .fields import block_from, gather_block
from .ranks import Ranks
from .reductions import quantile_inverted_cdf


class BlockView:
    def __init__(self, grid, ranks: Ranks = Ranks(), decomposition=None):
        self.grid, self.ranks, self.decomposition = grid, ranks, decomposition
        if decomposition is None or not ranks.several:
            ranges = [(0, n) for n in grid.cells]
        else:
            ranges = decomposition.cell_range(ranks.rank)
        self.first_cell = tuple(int(f) for f, _ in ranges)
        self.cells = tuple(int(e - f) for f, e in ranges)
        self.ghost = tuple(1 if n > 1 else 0 for n in grid.cells)
        self._halo = _core.BlockHalo(decomposition, ranks.rank, ranks.fortran_comm) if ranks.several else None
        self._owners = _owner_table(decomposition) if ranks.several else None

    @classmethod
    def of(cls, sim, grid) -> "BlockView":
        """The view of a simulation (one process for anything without ranks), kept on it."""
        cached = getattr(sim, "_block_view", None)
        if cached is not None:
            return cached
        ranks = getattr(sim, "ranks", None) or Ranks()
        view = cls(grid, ranks, getattr(sim, "decomposition", None))
        try:
            sim._block_view = view
        except AttributeError:
            pass
        return view

    @property
    def root(self) -> bool:
        return self.ranks.root

    @property
    def several(self) -> bool:
        return self.ranks.several

    # fields ---------------------------------------------------------------------------------
    def ghosted(self, block: np.ndarray) -> np.ndarray:
        """The rank's block of a cell field (scalar, or vector with a last axis of 3) with one
        ghost layer along each axis of more than one cell. Collective on several ranks."""
        block = np.asarray(block, dtype=float)
        if self._halo is None:
            out = block
            for axis, g in enumerate(self.ghost):
                if g:
                    out = _pad(out, axis, self.grid.periodic[axis])
            return out
        shape = tuple(n + 2 * g for n, g in zip(self.cells, self.ghost))
        inner = tuple(slice(g, g + n) for n, g in zip(self.cells, self.ghost))
        components = [block] if block.ndim == 3 else [block[..., c] for c in range(block.shape[3])]
        filled = []
        for values in components:
            field = np.zeros(shape)
            field[inner] = values
            self._halo.fill(field)
            self._edges_at_walls(field)
            filled.append(field)
        return filled[0] if block.ndim == 3 else np.stack(filled, axis=-1)

    def _edges_at_walls(self, field: np.ndarray) -> None:
        """Wall-side ghosts hold the edge cells, as on one process (never read by interpolate)."""
        for axis, g in enumerate(self.ghost):
            if not g or self.grid.periodic[axis]:
                continue
            lo = [slice(None)] * 3
            hi = [slice(None)] * 3
            if self.first_cell[axis] == 0:
                lo[axis], hi[axis] = 0, 1
                field[tuple(lo)] = field[tuple(hi)]
            if self.first_cell[axis] + self.cells[axis] == self.grid.cells[axis]:
                lo[axis], hi[axis] = -1, -2
                field[tuple(lo)] = field[tuple(hi)]

    def interpolate(self, ghosted: np.ndarray, points: np.ndarray, corners=None) -> np.ndarray:
        """Trilinear interpolation of a ghosted block at points of the block (or within half a
        cell of it): fluidbed.analysis.grid.interpolate on the block, the same weights and
        cell values. corners: those of the points (``corners``), to interpolate several fields
        at the same points."""
        return corner_sum(np.asarray(ghosted), *(corners or self.corners(points)))

    def corners(self, points: np.ndarray) -> tuple[list, list]:
        """The corner cells of the ghosted block and their weights for each point, per axis
        (``corner_sum``'s arguments)."""
        g = self.grid
        points = np.asarray(points, dtype=float).reshape(-1, 3)
        index, weight = [], []
        for a in range(3):
            n = g.cells[a]
            if n == 1:
                index.append((np.zeros(len(points), dtype=np.intp),))
                weight.append((np.ones(len(points)),))
                continue
            s = (points[:, a] - g.lo[a]) / g.spacing[a] - 0.5
            if g.periodic[a]:
                i0 = np.floor(s)
                frac = s - i0
                i0 = i0.astype(np.intp) - self.first_cell[a]
                i0 = np.where(i0 < -1, i0 + n, np.where(i0 > self.cells[a], i0 - n, i0))  # the block's image
            else:
                s = np.clip(s, 0.0, n - 1.0)
                i0 = np.minimum(np.floor(s).astype(np.intp), n - 2)
                frac = s - i0
                i0 = i0 - self.first_cell[a]
            i0 = np.clip(i0 + self.ghost[a], 0, self.cells[a] + 2 * self.ghost[a] - 2)
            index.append((i0, i0 + 1))
            weight.append((1.0 - frac, frac))
        return index, weight

    def gather_field(self, block: np.ndarray) -> np.ndarray | None:
        """The whole field on rank 0 (None elsewhere); the block itself on one process."""
        if not self.several:
            return np.asarray(block)
        block = np.asarray(block)
        first = self.first_cell + (0,) * (block.ndim - 3)
        return gather_block(self.ranks, first, block, tuple(self.grid.cells) + block.shape[3:])

    def block_of(self, whole: np.ndarray) -> np.ndarray:
        """This rank's block of a whole-grid field (scalar or vector)."""
        return block_from(whole, self.first_cell, self.cells)

    def bottom_layer(self, block: np.ndarray) -> np.ndarray | None:
        """The whole grid's bottom layer of cells (x index 0) of a field, on rank 0 (None
        elsewhere): what the blocks at the inlet hold of it."""
        block = np.asarray(block)
        layer = block[:1] if self.first_cell[0] == 0 else block[:0]
        if not self.several:
            return layer
        first = (0,) + self.first_cell[1:] + (0,) * (block.ndim - 3)
        return gather_block(self.ranks, first, np.ascontiguousarray(layer), (1,) + tuple(self.grid.cells[1:]) + block.shape[3:])

    # points ---------------------------------------------------------------------------------
    def owner(self, points: np.ndarray) -> np.ndarray:
        """The rank whose block holds each point (0 on one process)."""
        points = np.asarray(points, dtype=float).reshape(-1, 3)
        if self._owners is None:
            return np.zeros(len(points), dtype=np.intp)
        starts, table = self._owners
        coords = []
        for a in range(3):
            n = self.grid.cells[a]
            cell = np.floor((points[:, a] - self.grid.lo[a]) / self.grid.spacing[a]).astype(np.intp)
            cell = np.mod(cell, n) if self.grid.periodic[a] else np.clip(cell, 0, n - 1)
            coords.append(np.searchsorted(starts[a], cell, side="right") - 1)
        return table[coords[0], coords[1], coords[2]]

    def to_owners(self, rows: dict, owner: np.ndarray) -> dict:
        """Rows (arrays of equal length) sent to the ranks in `owner`; returns the rows this
        rank owns now: those it kept, then the arrivals in rank order. Collective."""
        if not self.several:
            return rows
        mine = owner == self.ranks.rank
        parcels = [None if r == self.ranks.rank else {k: v[owner == r] for k, v in rows.items()}
                   for r in range(self.ranks.size)]
        arrived = self.ranks.comm.alltoall(parcels)
        parts = [{k: v[mine] for k, v in rows.items()}] + [p for p in arrived if p is not None]
        return {k: np.concatenate([p[k] for p in parts]) for k in rows}

    def to_neighbours(self, rows: dict, owner: np.ndarray) -> dict:
        """to_owners for rows that move at most into an adjacent block (a tracer over one
        sub-step, which crosses at most half a cell, and every block is a cell wide or more):
        one exchange with the ranks of the adjacent blocks only, over a distributed-graph
        communicator, so that its cost does not grow with the rank count. Collective."""
        if not self.several:
            return rows
        graph, neighbours = self._neighbourhood()
        mine = owner == self.ranks.rank
        far = ~mine & ~np.isin(owner, neighbours)
        if far.any():  # cannot happen within half a cell: a bug, and the other ranks would wait
            import sys

            print(f"fluidbed: internal error: rank {self.ranks.rank}: {int(far.sum())} rows moved beyond the "
                  f"adjacent blocks (to ranks {sorted(set(owner[far].tolist()))[:5]})", file=sys.stderr, flush=True)
            self.ranks.comm.Abort(70)
        arrived = graph.neighbor_alltoall([{k: v[owner == r] for k, v in rows.items()} for r in neighbours])
        parts = [{k: v[mine] for k, v in rows.items()}] + list(arrived)
        return {k: np.concatenate([p[k] for p in parts]) for k in rows}

    def _neighbourhood(self):
        """(a graph communicator over the ranks of the blocks adjacent to this one, through
        faces, edges and corners and across periodic seams; those ranks in increasing order)."""
        if getattr(self, "_graph", None) is None:
            neighbours = adjacent_ranks(self.decomposition, self.ranks.rank, self.grid.periodic)
            graph = self.ranks.comm.Create_dist_graph_adjacent(neighbours, neighbours, reorder=False)
            self._graph = (graph, neighbours)
        return self._graph

    # reductions -----------------------------------------------------------------------------
    def sum_on_root(self, values):
        return sum_on_root(self.ranks, values)

    def maximum(self, value: float) -> float:
        return self.ranks.maximum(value)

    def total(self, value):
        return self.ranks.total(value)

    def quantile(self, values: np.ndarray, fraction: float) -> float:
        """numpy's inverted-CDF quantile of every rank's values (the same on every rank)."""
        return quantile_inverted_cdf(self.ranks, values, fraction)

    def broadcast(self, value):
        return self.ranks.comm.bcast(value, root=0) if self.several else value


def sum_on_root(ranks: Ranks, values):
    """The sum over every rank of an array, or of a dict of arrays, on rank 0 (None elsewhere):
    one message of all the values."""
    if not ranks.several:
        return values
    from mpi4py import MPI

    keys = sorted(values) if isinstance(values, dict) else [None]
    arrays = [np.asarray(values[k] if k is not None else values, dtype=float) for k in keys]
    flat = np.concatenate([a.ravel() for a in arrays]) if arrays else np.zeros(0)
    total = np.zeros_like(flat) if ranks.root else None
    ranks.comm.Reduce(flat, total, op=MPI.SUM, root=0)
    if not ranks.root:
        return None
    out, at = {}, 0
    for k, a in zip(keys, arrays):
        out[k] = total[at:at + a.size].reshape(a.shape)
        at += a.size
    return out if isinstance(values, dict) else out[None]


def _pad(values: np.ndarray, axis: int, periodic: bool) -> np.ndarray:
    """One ghost cell each side along axis: the periodic image, or the edge cell at a wall."""
    n = values.shape[axis]
    low = np.take(values, [n - 1 if periodic else 0], axis=axis)
    high = np.take(values, [0 if periodic else n - 1], axis=axis)
    return np.concatenate([low, values, high], axis=axis)


def adjacent_ranks(decomposition, rank: int, periodic) -> list[int]:
    """The ranks of the blocks that share a face, an edge or a corner with the rank's block
    (periodic axes wrap), itself left out; in increasing order."""
    _, table = _owner_table(decomposition)
    coords = np.asarray(decomposition.coordinates(rank))
    blocks = np.asarray(table.shape)
    found = set()
    for offset in np.ndindex(3, 3, 3):
        c = coords + np.asarray(offset) - 1
        inside = [(c[a] % blocks[a]) if periodic[a] else c[a] for a in range(3)]
        if all(0 <= inside[a] < blocks[a] for a in range(3)):
            found.add(int(table[tuple(inside)]))
    found.discard(rank)
    return sorted(found)


def _owner_table(decomposition):
    """(first cell of each block per axis, rank of each block's coordinates)."""
    blocks = tuple(decomposition.blocks)
    starts = [set() for _ in range(3)]
    table = np.zeros(blocks, dtype=np.intp)
    for rank in range(decomposition.rank_count):
        ranges = decomposition.cell_range(rank)
        coords = decomposition.coordinates(rank)
        table[tuple(coords)] = rank
        for a in range(3):
            starts[a].add(int(ranges[a][0]))
    return [np.array(sorted(s)) for s in starts], table
