"""Seconds per pressure solve across MPI ranks (cpp/poisson/hypre_poisson.hpp) against the
single-process solvers: the R3-like layer 384 x 384 (walled x, periodic y) and a 3-D box
96 x 48 x 48 (walled x, periodic y and z), both Neumann on the walls as the gas solver poses
them (singular), rhs random with zero mean, relative tolerance 1e-10, every solve from x = 0.

- hypre PCG + PFMG and PCG + SMG on 1 and 2 ranks (one thread each: hypre is built without
  OpenMP), the time of the slowest rank, and their set-up (the hierarchy, built once);
- MultigridCG and, for the periodic layer, FftPoisson on 1 and 2 OpenMP threads, through the
  stand-alone binding (the copy of rhs in and of x out included, as for hypre's blocks).

    python benchmarks/pressure_ranks.py [--repeats 5] [--json benchmarks/results/pressure-ranks.json]

The driver starts itself under mpirun for the hypre figures; run it on an idle machine.
"""
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("GOMP_SPINCOUNT", "3000000")  # as `fluidbed bench` runs

import argparse
import json
import shutil
import subprocess
import sys
import time

import numpy as np

GRIDS = {
    "layer 384x384": [384, 384, 1],
    "box 96x48x48": [96, 48, 48],
}
N, P = "neumann", "periodic"
LO = HI = [N, P, P]


def length_of(cells):
    return [1.0, cells[1] / cells[0], cells[2] / cells[0]]


def rhs_of(cells):
    rhs = np.random.default_rng(0).standard_normal(cells)
    return rhs - rhs.mean()


def timed(solve, repeats, barrier=lambda: None):
    solve()  # warm-up: first touch of memory, thread pool
    times = []
    for _ in range(repeats):
        barrier()
        t0 = time.perf_counter()
        report = solve()
        times.append(time.perf_counter() - t0)
    return min(times), float(np.median(times)), report


def worker(repeats):
    """One rank of the hypre runs (under mpirun): JSON lines on rank 0's stdout."""
    from mpi4py import MPI

    from fluidbed import _core

    comm = MPI.COMM_WORLD
    rank = comm.Get_rank()
    for name, cells in GRIDS.items():
        dec = _core.choose_decomposition(cells, [False, True, True], comm.Get_size())
        rhs = rhs_of(cells)
        ranges = dec.cell_range(rank)
        ghost = [1 if n > 1 else 0 for n in cells]
        for preconditioner in ("pfmg", "smg"):
            comm.Barrier()
            t0 = time.perf_counter()
            solver = _core.HyprePoisson(dec, rank, comm.py2f(), length_of(cells), LO, HI, preconditioner)
            setup = comm.allreduce(time.perf_counter() - t0, op=MPI.MAX)
            block = np.zeros(solver.shape)
            block[tuple(slice(g, g + e - f) for g, (f, e) in zip(ghost, ranges))] = rhs[
                tuple(slice(f, e) for f, e in ranges)]
            x = np.zeros(solver.shape)

            def solve():
                x[...] = 0.0
                return solver.solve(block, x)

            best, median, report = timed(solve, repeats, comm.Barrier)
            best, median = comm.allreduce(best, op=MPI.MAX), comm.allreduce(median, op=MPI.MAX)
            if rank == 0:
                print(json.dumps(dict(grid=name, solver=solver.name, ranks=comm.Get_size(), threads=1,
                                      blocks=list(dec.blocks), setup_seconds=setup, seconds_best=best,
                                      seconds_median=median, **report)), flush=True)
            del solver


def single_process(repeats, threads):
    from fluidbed import _core
    from fluidbed.gas import PoissonSolver

    _core.set_threads(threads)
    rows = []
    for name, cells in GRIDS.items():
        methods = ["multigrid", "fft"] if cells[2] == 1 else ["multigrid"]
        for method in methods:
            t0 = time.perf_counter()
            solver = PoissonSolver(cells, length_of(cells), LO, HI, method, 1e-10, 500)
            setup = time.perf_counter() - t0
            rhs = rhs_of(cells)

            def solve():
                solver.solve(rhs)
                return dict(solver.report)

            best, median, report = timed(solve, repeats)
            rows.append(dict(grid=name, solver=solver.name, ranks=1, threads=threads, setup_seconds=setup,
                             seconds_best=best, seconds_median=median, **report))
    return rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--json", default="benchmarks/results/pressure-ranks.json")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        worker(args.repeats)
        return

    from fluidbed.bench.machine import machine_record

    rows = single_process(args.repeats, 1) + single_process(args.repeats, 2)
    mpirun = shutil.which("mpirun")
    for ranks in (1, 2):
        command = [mpirun, "--allow-run-as-root", "--oversubscribe", "-np", str(ranks), "-x", "OMP_NUM_THREADS=1",
                   sys.executable, __file__, "--worker", "--repeats", str(args.repeats)]
        done = subprocess.run(command, capture_output=True, text=True, check=True)
        rows += [json.loads(line) for line in done.stdout.splitlines() if line.startswith("{")]
    for r in rows:
        print(f"{r['grid']:>14}  {r['solver']:>16}  ranks {r['ranks']} threads {r['threads']}: "
              f"{r['seconds_best'] * 1e3:8.2f} ms best, {r['seconds_median'] * 1e3:8.2f} ms median, "
              f"{r['iterations']:3d} iterations, residual {r['relative_residual']:.1e}, "
              f"set-up {r['setup_seconds'] * 1e3:.1f} ms")
    with open(args.json, "w") as f:
        json.dump(dict(meta=machine_record(), tolerance=1e-10, rows=rows), f, indent=1)


if __name__ == "__main__":
    main()
