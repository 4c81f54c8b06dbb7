"""Run under mpirun by test_block_view.py: each rank checks what the on-the-fly analyses read of
its block (fluidbed.parallel.block_view) against the whole-grid functions one process uses, and
prints 'ok <rank> tracers <n>' (an AssertionError otherwise). Checks:
- ghosted: the block with its ghost layer is the padded whole field's slice (seams, periodic
  images, corners through two hops, edge cells at the walls);
- interpolate at the rank's points equals analysis.grid.interpolate on the whole field, bit for
  bit; owner agrees with the decomposition's owner_of_cell;
- sum_on_root, quantile;
- the ranks of the adjacent blocks (where a tracer's sub-step can take it), from the blocks'
  cell ranges;
- tracers in a swirling, rising, time-varying flow that carries them across every seam: the
  record rank 0 keeps is bit for bit that of one process (no tracer lost or duplicated), also
  when the cloud is gathered for a checkpoint and handed back to the ranks in the middle (the
  same count), and when a one-process cloud is handed to the ranks (1 -> N) or the ranks'
  cloud continues on one process (N -> 1)."""

import pickle
import sys

import numpy as np
from mpi4py import MPI

from fluidbed import _core
from fluidbed.analysis.grid import Grid, interpolate
from fluidbed.analysis.residence_time import TracerCloud
from fluidbed.parallel.block_view import BlockView, adjacent_ranks
from fluidbed.parallel.ranks import Ranks

comm = MPI.COMM_WORLD
rank = comm.Get_rank()
cells = tuple(int(v) for v in sys.argv[1].split("x"))
blocks = [int(v) for v in sys.argv[2].split("x")]
periodic = (False, True, True)
grid = Grid(lo=(0.0, 0.0, 0.0), length=np.array(cells) * 1e-3, cells=cells, periodic=periodic)
decomposition = _core.Decomposition(list(cells), blocks, list(periodic))
view = BlockView(grid, Ranks(comm, rank, comm.Get_size()), decomposition)
one = BlockView(grid)
rng = np.random.default_rng(7)  # the same numbers on every rank

# ghosted blocks: the padded whole field's slice
for whole in (rng.random(cells), rng.random(cells + (3,))):
    got = view.ghosted(view.block_of(whole))
    padded = one.ghosted(whole)
    window = tuple(slice(f, f + n + 2 * g) for f, n, g in zip(view.first_cell, view.cells, view.ghost))
    np.testing.assert_array_equal(got, padded[window])

# the adjacent blocks, from the cell ranges alone: along every axis the ranges meet or overlap
# (through the periodic seam too), so a tracer that crosses at most half a cell reaches no other
def touching(a, b, n, wraps):
    (a0, a1), (b0, b1) = a, b
    shifts = (-n, 0, n) if wraps else (0,)
    return any(a0 <= b1 + s and b0 + s <= a1 for s in shifts)


mine_range = decomposition.cell_range(rank)
expected = sorted(r for r in range(comm.Get_size()) if r != rank and all(
    touching(mine_range[a], decomposition.cell_range(r)[a], cells[a], periodic[a]) for a in range(3)))
assert adjacent_ranks(decomposition, rank, periodic) == expected, (adjacent_ranks(decomposition, rank, periodic), expected)

# interpolation and ownership
scalar, vector = rng.random(cells), rng.random(cells + (3,))
points = rng.random((2000, 3)) * grid.length
owner = view.owner(points)
for p, r in zip(points[:200], owner[:200]):
    cell = [min(int(p[a] / grid.spacing[a]), cells[a] - 1) for a in range(3)]
    assert r == decomposition.owner_of_cell(cell), (p, r)
mine = owner == rank
for whole in (scalar, vector):
    got = view.interpolate(view.ghosted(view.block_of(whole)), points[mine])
    np.testing.assert_array_equal(got, interpolate(grid, whole, points[mine]))

# reductions
total = view.sum_on_root({"a": np.full(5, rank + 1.0), "b": np.ones((2, 3))})
if rank == 0:
    size = comm.Get_size()
    np.testing.assert_array_equal(total["a"], np.full(5, size * (size + 1) / 2))
    np.testing.assert_array_equal(total["b"], np.full((2, 3), float(size)))
values = rng.random(3001)
share = np.array_split(values, comm.Get_size())[rank]
assert view.quantile(share, 0.99) == np.quantile(values, 0.99, method="inverted_cdf")


# tracers in a flow that crosses every seam: rising, swirling laterally, changing in time
def flow(time):
    x, y, z = (grid.centres(a) for a in range(3))
    X, Y, Z = np.meshgrid(x, y, z, indexing="ij")
    u = np.empty(cells + (3,))
    u[..., 0] = 0.02 + 0.01 * np.sin(2 * np.pi * Y / grid.length[1] + 40 * time)
    u[..., 1] = 0.03 * np.cos(2 * np.pi * X / grid.length[0]) + 0.01 * np.sin(60 * time)
    u[..., 2] = 0.02 * np.sin(2 * np.pi * (X / grid.length[0] + Y / grid.length[1])) if cells[2] > 1 else 0.0
    eps = 0.7 + 0.2 * np.cos(2 * np.pi * (X / grid.length[0] - 30 * time))
    return u, eps


def run(cloud, v, calls, start=0, previous=None):
    """`calls` analysis calls as ResidenceTimeHook makes them (fields as the view's blocks)."""
    for c in range(start, start + calls):
        t = 0.05 * c
        u, eps = (v.block_of(f) for f in flow(t))
        if previous is not None:
            cloud.advance(previous[0], t, u, eps, previous[1], previous[2], view=v)
        cloud.emit(t, u, 25, eps, view=v)
        previous = (t, u, eps)
    return previous


def whole_previous(previous, v):
    return (previous[0], v.gather_field(previous[1]), v.gather_field(previous[2]))


def local_previous(previous, v):
    return (previous[0], v.block_of(previous[1]), v.block_of(previous[2]))


reference = TracerCloud(grid, seed=3)
run(reference, one, 30)  # every rank computes the one-process run for itself
assert reference.alive > 0 and np.isfinite(reference.arrival_time[:, -1]).sum() > 50


def check(cloud, v, label):
    whole = cloud.gathered(v) if v is view else cloud
    if rank == 0:
        for name in ("emission_time", "arrival_time", "path_integral"):
            np.testing.assert_array_equal(getattr(whole, name), getattr(reference, name), err_msg=f"{label}: {name}")
        np.testing.assert_array_equal(whole.live["row"], reference.live["row"], err_msg=label)
        np.testing.assert_array_equal(whole.live["position"], reference.live["position"], err_msg=label)


# on the ranks all along
cloud = TracerCloud(grid, seed=3)
run(cloud, view, 30)
assert (view.owner(cloud.live["position"]) == rank).all()  # every rank holds what its block holds
alive = comm.allreduce(cloud.alive)
assert alive == reference.alive, (alive, reference.alive)
check(cloud, view, "on the ranks")

# gathered for a checkpoint after 12 calls (pickled, as resume.py does), handed back, continued
cloud = TracerCloud(grid, seed=3)
previous = run(cloud, view, 12)
saved = pickle.dumps((cloud.gathered(view), whole_previous(previous, view)))
whole, kept = comm.bcast(pickle.loads(saved) if rank == 0 else None, root=0)
cloud = whole.localized(view)
run(cloud, view, 18, start=12, previous=local_previous(kept, view))
check(cloud, view, "gathered and handed back")

# 1 -> N: a one-process cloud (every rank has made it) handed to the ranks
single = TracerCloud(grid, seed=3)
previous = run(single, one, 12)
cloud = single.localized(view)
run(cloud, view, 18, start=12, previous=local_previous(previous, view))
check(cloud, view, "1 -> N")

# N -> 1: the ranks' cloud continued on one process (rank 0)
cloud = TracerCloud(grid, seed=3)
previous = run(cloud, view, 12)
whole, kept = cloud.gathered(view), whole_previous(previous, view)
if rank == 0:
    run(whole, one, 18, start=12, previous=kept)
    check(whole, one, "N -> 1")

print(f"ok {rank} tracers {alive}", flush=True)
