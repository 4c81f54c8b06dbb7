"""Run under mpirun by test_halo.py: each rank checks its block's halo exchange and prints
one line 'ok <rank>' (an AssertionError otherwise). Checks:
- fill: every ghost not beyond a wall holds the global cell it images (periodic wrap included);
- fold: the adjoint of fill, <fill(u), v> = <u, fold(v)> summed over all ranks, and it
  conserves the total of what was deposited."""

import sys

import numpy as np
from mpi4py import MPI

from fluidbed import _core

comm = MPI.COMM_WORLD
rank = comm.Get_rank()
cells = [int(v) for v in sys.argv[1].split("x")]
periodic = [False, True, True]
if len(sys.argv) > 2:  # given blocks, to cut periodic seams and make corners
    dec = _core.Decomposition(cells, [int(v) for v in sys.argv[2].split("x")], periodic)
else:
    dec = _core.choose_decomposition(cells, periodic, comm.Get_size())
halo = _core.BlockHalo(dec, rank, comm.py2f())
ranges = dec.cell_range(rank)
ghost = [1 if n > 1 else 0 for n in cells]

# global index of each storage slot (ghosts included), wrapped on periodic axes; -1 beyond a wall
axes = []
for d in range(3):
    first, end = ranges[d]
    idx = np.arange(first - ghost[d], end + ghost[d])
    if periodic[d]:
        idx = np.mod(idx, cells[d])
    else:
        idx = np.where((idx < 0) | (idx >= cells[d]), -1, idx)
    axes.append(idx)
I, J, K = np.meshgrid(*axes, indexing="ij")
beyond_wall = (I < 0) | (J < 0) | (K < 0)
global_index = ((I * cells[1] + J) * cells[2] + K).astype(float)
interior = np.zeros(halo.shape, dtype=bool)
interior[tuple(slice(g, g + e - f) for g, (f, e) in zip(ghost, ranges))] = True

field = np.where(interior, global_index, -7.0)
halo.fill(field)
assert np.array_equal(field[~beyond_wall], global_index[~beyond_wall]), "fill: a ghost holds the wrong cell"
assert np.all(field[beyond_wall] == -7.0), "fill touched a wall ghost"

rng = np.random.default_rng(rank)
u = np.where(interior, rng.standard_normal(halo.shape), 0.0)
v = np.where(beyond_wall, 0.0, rng.standard_normal(halo.shape))
fu = u.copy()
halo.fill(fu)
fv = v.copy()
halo.fold(fv)
left = comm.allreduce(float(np.sum(np.where(beyond_wall, 0.0, fu) * v)))
right = comm.allreduce(float(np.sum(u * fv)))
assert abs(left - right) <= 1e-12 * max(1.0, abs(left)), f"fold is not the adjoint of fill: {left} vs {right}"
assert np.all(fv[~interior & ~beyond_wall] == 0.0), "fold left values in exchanged ghosts"
total_before = comm.allreduce(float(v.sum()))
total_after = comm.allreduce(float(fv[interior].sum()))
assert abs(total_before - total_after) <= 1e-12 * max(1.0, abs(total_before)), "fold lost a deposit"
print(f"ok {rank} blocks {list(dec.blocks)}", flush=True)
