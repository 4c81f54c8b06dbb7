"""The decomposition's geometry (cpp/core/decomposition.hpp): blocks tile the grid, neighbours
agree with each other, and the automatic choice has the fewest seam faces, each checked against
an owner map of every cell built here with numpy."""

import itertools

import numpy as np
import pytest

from fluidbed import _core


def owner_map(dec) -> np.ndarray:
    """The rank owning each cell, painted from the blocks' cell ranges."""
    owner = np.full(dec.cells, -1)
    for rank in range(dec.rank_count):
        (x0, x1), (y0, y1), (z0, z1) = dec.cell_range(rank)
        assert np.all(owner[x0:x1, y0:y1, z0:z1] == -1), "blocks overlap"
        owner[x0:x1, y0:y1, z0:z1] = rank
    return owner


def faces_between_ranks(owner: np.ndarray, periodic) -> int:
    """Cell faces whose two cells belong to different ranks (periodic seams included)."""
    total = 0
    for axis in range(3):
        total += int(np.count_nonzero(np.diff(owner, axis=axis)))
        if periodic[axis] and owner.shape[axis] > 1:
            first = np.take(owner, 0, axis=axis)
            last = np.take(owner, -1, axis=axis)
            total += int(np.count_nonzero(first != last))
    return total


SPLITS = [((40, 30, 1), (2, 1, 1)), ((40, 30, 1), (1, 3, 1)), ((17, 13, 11), (2, 3, 2)), ((9, 8, 7), (3, 1, 2))]


@pytest.mark.parametrize("cells, blocks", SPLITS)
def test_blocks_tile_the_grid_evenly(cells, blocks):
    dec = _core.Decomposition(cells, blocks, [False, True, True])
    owner = owner_map(dec)
    assert np.all(owner >= 0), "every cell has an owner"
    for axis in range(3):
        widths = {dec.cell_range(r)[axis][1] - dec.cell_range(r)[axis][0] for r in range(dec.rank_count)}
        assert max(widths) - min(widths) <= 1
    for cell in itertools.product(*(range(0, n, max(1, n // 4)) for n in cells)):
        assert dec.owner_of_cell(list(cell)) == owner[cell]
    assert dec.seam_faces == faces_between_ranks(owner, dec.periodic)


@pytest.mark.parametrize("cells, blocks", SPLITS)
def test_neighbours_agree_and_sides_are_classified(cells, blocks):
    periodic = [False, True, True]
    dec = _core.Decomposition(cells, blocks, periodic)
    owner = owner_map(dec)
    for rank, axis, high in itertools.product(range(dec.rank_count), range(3), (False, True)):
        other = dec.neighbor(rank, axis, high)
        kind = dec.side(rank, axis, high)
        if other == -1:
            assert kind == "wall" and not periodic[axis]
            continue
        assert dec.neighbor(other, axis, not high) == rank
        assert kind == ("periodic" if other == rank else "neighbor")
        # the cell just across the side belongs to that rank (wrapping through a periodic seam)
        (x0, x1), (y0, y1), (z0, z1) = dec.cell_range(rank)
        corner = [x0, y0, z0]
        corner[axis] = (dec.cell_range(rank)[axis][1] if high else dec.cell_range(rank)[axis][0] - 1) % cells[axis]
        assert owner[tuple(corner)] == other


@pytest.mark.parametrize("cells, periodic, ranks", [((384, 384, 1), (False, True, True), 2),
                                                    ((384, 384, 1), (False, True, True), 3),
                                                    ((384, 192, 192), (False, True, True), 8),
                                                    ((96, 64, 8), (False, True, True), 6),
                                                    ((60, 20, 20), (False, False, False), 4)])
def test_the_automatic_choice_has_the_fewest_seam_faces(cells, periodic, ranks):
    dec = _core.choose_decomposition(list(cells), list(periodic), ranks)
    assert dec.rank_count == ranks
    best = None
    for px, py in itertools.product(range(1, ranks + 1), repeat=2):
        if ranks % (px * py):
            continue
        pz = ranks // (px * py)
        if any(p > 1 and (n == 1 or n // p < 2) for n, p in zip(cells, (px, py, pz))):
            continue
        trial = _core.Decomposition(list(cells), [px, py, pz], list(periodic))
        faces = faces_between_ranks(owner_map(trial), periodic)
        best = faces if best is None else min(best, faces)
    assert faces_between_ranks(owner_map(dec), periodic) == best
    if cells[2] == 1:
        assert dec.blocks[2] == 1  # a 2-D layer is never cut across its one cell


def test_one_rank_is_the_whole_grid_with_periodic_images():
    dec = _core.choose_decomposition([76, 24, 1], [False, True, True], 1)
    assert list(dec.blocks) == [1, 1, 1] and dec.seam_faces == 0
    assert [dec.side(0, 0, h) for h in (False, True)] == ["wall", "wall"]
    assert dec.side(0, 1, True) == "periodic" and dec.neighbor(0, 1, True) == 0


def test_a_rank_count_that_does_not_fit_the_grid_is_refused():
    with pytest.raises(ValueError, match="no split of the grid 4 x 4 x 1 into 7 blocks"):
        _core.choose_decomposition([4, 4, 1], [False, True, True], 7)
