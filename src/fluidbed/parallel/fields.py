"""Cell fields of a decomposed grid for the analyses that need the whole field at once (bubble
labelling, §5.4.1): each rank's block gathered onto rank 0, the place every rank's interior
cells belong in. Gathering costs 8 bytes per cell and field on rank 0 (113 MB for the 14 M cells
of Table 3) and one message per rank (0.08-0.22 s for Table 3's grid from 2 ranks on the
2-core test machine, benchmarks/README.md); labelling then runs as on one process, so bubbles
cut by a rank seam or a periodic seam are found whole."""

from __future__ import annotations

import numpy as np

from .ranks import Ranks


def block_of(field: np.ndarray, decomposition, rank: int) -> np.ndarray:
    """The rank's interior cells of a whole-grid field (the inverse of gather_field)."""
    ranges = decomposition.cell_range(rank)
    return block_from(field, [first for first, _ in ranges], [end - first for first, end in ranges])


def gather_field(ranks: Ranks, decomposition, block: np.ndarray) -> np.ndarray | None:
    """The whole field on rank 0 from every rank's interior block (None on the others)."""
    if not ranks.several:
        return block
    expected = tuple(end - first for first, end in decomposition.cell_range(ranks.rank))
    if block.shape != expected:
        raise ValueError(f"rank {ranks.rank}'s block has shape {block.shape}, its cells are {expected}")
    first = [f for f, _ in decomposition.cell_range(ranks.rank)]
    return gather_block(ranks, first, block, decomposition.cells)


def gather_block(ranks: Ranks, first_cell, block: np.ndarray, whole_shape) -> np.ndarray | None:
    """The whole array on rank 0 from every rank's block starting at index first_cell (cell or
    face fields alike: each rank hands the entries it holds; None on the others)."""
    if not ranks.several:
        return np.array(block)
    parts = ranks.comm.gather((tuple(first_cell), np.ascontiguousarray(block)), root=0)
    if not ranks.root:
        return None
    whole = np.empty(tuple(whole_shape), dtype=block.dtype)
    for first, part in parts:
        whole[tuple(slice(f, f + n) for f, n in zip(first, part.shape))] = part
    return whole


def block_from(whole: np.ndarray, first_cell, shape) -> np.ndarray:
    """The block of a whole-grid array (cell or face field) that starts at first_cell."""
    return np.ascontiguousarray(whole[tuple(slice(f, f + n) for f, n in zip(first_cell, shape))])
