"""Gas-phase throughput: seconds per pressure solve and per full gas step.

Grids: the paper's 2-D grid (384 x 384 x 1) and 128^3, each with the FFT and the multigrid-CG
pressure solver, in a lateral-periodic column with inflow at the bottom and outflow at the top.
Prints a table and writes JSON (``--output``). Usage: ``python -m fluidbed.bench.gas``.
"""
from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

from fluidbed import _core
from fluidbed.gas import GasSolver, PoissonSolver

from .machine import machine_record

GRIDS = {"384x384": (384, 384, 1), "128^3": (128, 128, 128)}
SOLVERS = ("fft", "multigrid")


def _best(fn, repeats):
    fn()  # warm-up: first-touch of memory, FFTW wisdom, thread pool
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times), float(np.median(times))


def bench_solve(cells, method, repeats):
    length = [1.0, cells[1] / cells[0], cells[2] / cells[0]]
    solver = PoissonSolver(list(cells), length, ["neumann", "periodic", "periodic"],
                           ["neumann", "periodic", "periodic"], method)
    rng = np.random.default_rng(0)
    rhs = rng.standard_normal(cells)
    rhs -= rhs.mean()
    # timed through the binding: the copy of rhs in and of x out is included
    best, median = _best(lambda: solver.solve(rhs), repeats)
    return {"seconds_best": best, "seconds_median": median, **solver.report}


def bench_step(cells, method, repeats, sub_iterations=2):
    dx = 1.0 / cells[0]
    length = (cells[0] * dx, cells[1] * dx, cells[2] * dx)
    gas = GasSolver(cells, length, density=1.2, viscosity=1.8e-5, gravity=(-9.81, 0, 0),
                    inflow_velocity=0.1, sub_iterations=sub_iterations, pressure_solver=method)
    rng = np.random.default_rng(1)
    eps = 0.6 + 0.3 * rng.random(cells)
    gas.volume_fraction[:] = eps
    gas.volume_fraction_next[:] = eps
    gas.refresh()
    dt = 0.2 * dx / 0.5
    gas.step(dt)
    best, median = _best(lambda: gas.step(dt), repeats)
    its = [r["iterations"] for r in gas.last_pressure_reports]
    return {"seconds_best": best, "seconds_median": median, "sub_iterations": sub_iterations,
            "pressure_iterations": its}


def run(grids, repeats):
    results = {"threads": _core.max_threads(), **machine_record(),
               "cpu_count": os.cpu_count(), "grids": {}}
    for name in grids:
        cells = GRIDS[name]
        entry = {"cells": cells}
        for method in SOLVERS:
            reps = repeats if not (method == "multigrid" and cells[2] > 1) else max(1, repeats // 2)
            entry[method] = {"solve": bench_solve(cells, method, reps),
                             "step": bench_step(cells, method, max(1, reps // 2))}
        entry["multigrid_over_fft_solve"] = (entry["multigrid"]["solve"]["seconds_best"]
                                             / entry["fft"]["solve"]["seconds_best"])
        entry["multigrid_over_fft_step"] = (entry["multigrid"]["step"]["seconds_best"]
                                            / entry["fft"]["step"]["seconds_best"])
        results["grids"][name] = entry
    return results


def table(results):
    lines = [f"gas benchmark, {results['threads']} thread(s)",
             f"{'grid':>8} {'solver':>10} {'solve [s]':>11} {'its':>4} {'residual':>9} "
             f"{'step [s]':>10} {'step its':>9}"]
    for name, e in results["grids"].items():
        for method in SOLVERS:
            s, t = e[method]["solve"], e[method]["step"]
            lines.append(f"{name:>8} {method:>10} {s['seconds_best']:11.4g} {s['iterations']:4d} "
                         f"{s['relative_residual']:9.1e} {t['seconds_best']:10.4g} "
                         f"{'/'.join(map(str, t['pressure_iterations'])):>9}")
        lines.append(f"{name:>8} {'mg / fft':>10} {e['multigrid_over_fft_solve']:11.3g} "
                     f"{'':4} {'':9} {e['multigrid_over_fft_step']:10.3g}")
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(prog="fluidbed bench gas", description=__doc__.splitlines()[0])
    parser.add_argument("--grid", choices=sorted(GRIDS), action="append",
                        help="grid to measure (repeatable; default: all)")
    parser.add_argument("--repeats", type=int, default=6, help="timed repetitions (best is kept)")
    parser.add_argument("--threads", type=int, default=0, help="OpenMP threads (0: keep)")
    parser.add_argument("--output", default="gas-bench.json", help="JSON file to write")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error("--repeats must be >= 1")
    if args.threads > 0:
        _core.set_threads(args.threads)
    results = run(args.grid or list(GRIDS), args.repeats)
    print(table(results))
    tmp = args.output + ".tmp"
    with open(tmp, "w") as f:
        json.dump(results, f, indent=2)
    os.replace(tmp, args.output)
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
