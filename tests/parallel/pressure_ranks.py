"""Run under mpirun by test_pressure_ranks.py: every rank solves its block of one pressure
problem with HyprePoisson (cpp/poisson/hypre_poisson.hpp); rank 0 gathers the solution and
checks it against the single-process MultigridCG solution and against an independent numpy
residual of the discrete Laplacian. Each rank prints 'ok <rank>' (an AssertionError otherwise).

    pressure_ranks.py CASE [BLOCKS] [PRECONDITIONER]     BLOCKS like 1x2x1, or 'auto'
    pressure_ranks.py errors                              the refusals, on 3 ranks
"""

import sys

import numpy as np
from mpi4py import MPI

from fluidbed import _core
from fluidbed.gas import PoissonSolver

P, N, D = "periodic", "neumann", "dirichlet"
# cells, box length, (lo, hi) per direction; sizes neither even nor equal, so that seams, odd
# periods and anisotropic spacing all come in
CASES = {
    # the R3-like layer: walled vertical x, periodic lateral y (singular: Neumann and periodic)
    "layer": ([24, 19, 1], [0.12, 0.08, 0.005], [(N, N), (P, P), (P, P)]),
    # 3-D box, walled x, periodic y and z
    "box": ([11, 10, 9], [1.1, 0.9, 1.0], [(N, N), (P, P), (P, P)]),
    # fully periodic, 3-D (singular, no wall at all)
    "periodic": ([8, 9, 10], [1.0, 1.0, 1.2], [(P, P), (P, P), (P, P)]),
    # the layer with an outflow (Dirichlet) top: not singular
    "outflow": ([22, 15, 1], [0.1, 0.07, 0.005], [(N, D), (P, P), (P, P)]),
    # hypre's SMG takes periods of 2^k or 3 * 2^k cells only (hypre_poisson.cpp)
    "box-smg": ([11, 12, 8], [1.1, 0.9, 1.0], [(N, N), (P, P), (P, P)]),
    "outflow-smg": ([21, 16, 1], [0.1, 0.07, 0.005], [(N, D), (P, P), (P, P)]),
}

comm = MPI.COMM_WORLD
rank, size = comm.Get_rank(), comm.Get_size()
case = sys.argv[1]


def abort_all(kind, value, trace):
    """A failed check on one rank must not leave the others waiting in a collective."""
    sys.__excepthook__(kind, value, trace)
    sys.stderr.flush()
    comm.Abort(1)


sys.excepthook = abort_all


def refusal(cells, blocks, lo, hi, preconditioner="pfmg", rank_count=None):
    """The message HyprePoisson's constructor refuses with (every rank alike)."""
    dec = _core.Decomposition(cells, blocks, [b == P for b in lo])
    try:
        _core.HyprePoisson(dec, rank, comm.py2f(), [1.0, 1.0, 1.0], lo, hi, preconditioner)
    except ValueError as error:
        return str(error)
    raise AssertionError(f"HyprePoisson accepted {cells} in {blocks} blocks ({preconditioner})")


if case == "errors":
    assert size == 3
    walls = [N, P, P], [N, P, P]
    for message in (
        refusal([5, 8, 1], [3, 1, 1], *walls),       # blocks of 1 or 2 cells along x
        refusal([9, 5, 1], [1, 3, 1], *walls),       # across the periodic direction
        refusal([9, 8, 1], [1, 1, 3], *walls),       # cutting the single cell of a 2-D layer
        refusal([9, 8, 1], [1, 1, 1], *walls),       # one block for three ranks
        refusal([9, 15, 1], [3, 1, 1], *walls, "smg"),
        refusal([9, 8, 1], [3, 1, 1], *walls, "amg"),
    ):
        if rank == 0:  # every rank refuses alike; one line, not lines interleaved
            print(f"refused: {message}", flush=True)
    print(f"ok {rank}", flush=True)
    sys.exit(0)
blocks = sys.argv[2] if len(sys.argv) > 2 else "auto"
preconditioner = sys.argv[3] if len(sys.argv) > 3 else "pfmg"
cells, length, bcs = CASES[case]
lo, hi = [b[0] for b in bcs], [b[1] for b in bcs]
periodic = [b[0] == P for b in bcs]
if blocks == "auto":
    dec = _core.choose_decomposition(cells, periodic, size)
else:
    dec = _core.Decomposition(cells, [int(v) for v in blocks.split("x")], periodic)

TOL = 1e-13  # tight, so that two solvers of the same system agree to ~1e-10
solver = _core.HyprePoisson(dec, rank, comm.py2f(), length, lo, hi, preconditioner, TOL, 500)

rng = np.random.default_rng(7)  # the same global rhs on every rank
rhs = rng.standard_normal(cells) + 0.3  # a non-zero mean: the singular cases must remove it
ranges = dec.cell_range(rank)
ghost = [1 if n > 1 else 0 for n in cells]
inner = tuple(slice(g, g + e - f) for g, (f, e) in zip(ghost, ranges))
mine = tuple(slice(f, e) for f, e in ranges)
rhs_block = np.full(solver.shape, np.nan)  # ghosts must not be read
rhs_block[inner] = rhs[mine]
x_block = np.zeros(solver.shape)
report = solver.solve(rhs_block, x_block)
# x is the initial guess: solving again from the solution, the solver reused, changes nothing
again = x_block.copy()
second = solver.solve(rhs_block, again)
assert second["iterations"] <= 1, f"{second['iterations']} iterations from the converged solution"
assert np.abs(again - x_block).max() <= 1e-12 * np.abs(x_block).max(), "a second solve moved the solution"

# ghosts that are not beyond a wall hold the neighbour's (or periodic image's) solution
pieces = comm.gather((ranges, x_block), root=0)
reports = comm.gather(report, root=0)
if rank == 0:
    x = np.empty(cells)
    for (r, block) in pieces:
        x[tuple(slice(f, e) for f, e in r)] = block[tuple(slice(g, g + e - f) for g, (f, e) in zip(ghost, r))]
    assert all(rep == reports[0] for rep in reports), f"ranks disagree on the report: {reports}"
    singular = all(D not in b for d, b in enumerate(bcs) if cells[d] > 1)

    # the independent residual: lap(x) with numpy shifts, conditions folded in as in poisson.hpp
    def laplacian(v):
        out = np.zeros_like(v)
        for d in range(3):
            if cells[d] == 1:
                continue
            w = (cells[d] / length[d]) ** 2
            if bcs[d][0] == P:
                out += w * (np.roll(v, 1, d) + np.roll(v, -1, d) - 2 * v)
                continue
            pad = [(0, 0)] * 3
            pad[d] = (1, 1)
            g = np.pad(v, pad)
            first = [slice(None)] * 3
            last = [slice(None)] * 3
            first[d], last[d] = 0, -1
            g[tuple(first)] = v.take(0, d) * (1 if bcs[d][0] == N else -1)   # even / odd mirror
            g[tuple(last)] = v.take(-1, d) * (1 if bcs[d][1] == N else -1)
            lower = [slice(None)] * 3
            upper = [slice(None)] * 3
            lower[d], upper[d] = slice(0, -2), slice(2, None)
            out += w * (g[tuple(lower)] + g[tuple(upper)] - 2 * v)
        return out

    target = rhs - rhs.mean() if singular else rhs
    residual = np.linalg.norm(target - laplacian(x)) / np.linalg.norm(target)
    assert residual <= 1e-12, f"numpy residual {residual:.3e} (hypre says {report['relative_residual']:.3e})"
    assert abs(report["rhs_norm"] - np.linalg.norm(target)) <= 1e-12 * np.linalg.norm(target), \
        f"rhs_norm {report['rhs_norm']} against numpy {np.linalg.norm(target)}"
    assert abs(report["relative_residual"] - residual) <= 1e-12, (report["relative_residual"], residual)
    if singular:
        assert abs(x.mean()) <= 1e-13 * np.abs(x).max(), f"global mean {x.mean():.3e} is not zero"

    reference = PoissonSolver(cells, length, lo, hi, "multigrid", TOL, 500)
    x_mg = reference.solve(rhs)
    difference = np.abs(x - x_mg).max() / np.abs(x_mg).max()
    assert difference <= 1e-10, f"hypre and multigrid differ by {difference:.3e} (relative, max norm)"

    # every ghost that images a cell (across a rank seam or a periodic seam) holds that cell's value
    for (r, block) in pieces:
        axes = []
        for d in range(3):
            idx = np.arange(r[d][0] - ghost[d], r[d][1] + ghost[d])
            axes.append(np.mod(idx, cells[d]) if periodic[d] else idx)
        inside = [(a >= 0) & (a < cells[d]) for d, a in enumerate(axes)]
        mask = np.ix_(*inside)
        expected = x[np.ix_(*[a[m] for a, m in zip(axes, inside)])]
        assert np.array_equal(block[mask], expected), "a ghost of x does not hold its cell's solution"
    print(f"solution {case} blocks {list(dec.blocks)} {preconditioner}: iterations {report['iterations']} "
          f"(multigrid {reference.report['iterations']}), residual {residual:.2e}, vs multigrid {difference:.2e}",
          flush=True)
comm.Barrier()
print(f"ok {rank}", flush=True)
