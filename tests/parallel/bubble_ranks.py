"""Run under mpirun by test_bubble_ranks.py: a synthetic bubble cut by a rank seam and by the
periodic seam, held as blocks by the ranks, gathered (parallel/fields.py) and labelled on rank 0.
Rank 0 prints the bubbles found: 'bubbles COUNT AREA ...'."""

import sys

import numpy as np
from mpi4py import MPI

from fluidbed import _core
from fluidbed.analysis.bubbles import identify_bubbles
from fluidbed.analysis.grid import Grid
from fluidbed.parallel import Ranks
from fluidbed.parallel.fields import block_of, gather_field

from bubble_field import synthetic_field

comm = MPI.COMM_WORLD
ranks = Ranks(comm, comm.Get_rank(), comm.Get_size())
cells, blocks = [int(v) for v in sys.argv[1].split("x")], [int(v) for v in sys.argv[2].split("x")]
dec = _core.Decomposition(cells, blocks, [False, True, True])
whole = synthetic_field(cells)  # every rank can build it; each keeps only its block
eps = gather_field(ranks, dec, block_of(whole, dec, ranks.rank))
if ranks.root:
    assert np.array_equal(eps, whole)
    grid = Grid([0, 0, 0], [c * 1e-3 for c in cells], cells, (False, True, True))
    found = identify_bubbles(eps, grid)
    print("bubbles", len(found.measure), " ".join(f"{v:.6e}" for v in sorted(found.measure)))
