"""Cost of the particle -> gas mollification (Eqs. 17-19), both kernels (`gas.mollifier`: tensor,
the default, and the paper's radial one) timed alternately in one process, so that the machine's
drift falls on both: seconds per scatter (one scalar, e.g. the solid volume) and per scatter5
(the coupled step's five quantities), 1 and 2 threads, for the R3 lattice (212,552 particles on
384 x 384 x 1 cells) and a 3-D box (100^3 particles on 64^3 cells); plus the radial kernel's
direct quadrature per particle, which its table replaces.

    python benchmarks/mollify.py [--repeats 5] [--json out.json]
"""
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # idle BLAS threads would compete with OpenMP
os.environ.setdefault("GOMP_SPINCOUNT", "3000000")  # as `fluidbed bench` runs

import argparse
import json
import platform
import time

import numpy as np

from fluidbed import Case, _core
from fluidbed.simulation.initial import lattice_particles


def r3_configuration():
    case = Case.load("R3")
    particles = lattice_particles(case)
    geometry = dict(cells=tuple(case.cells), lo=(0.0, 0.0, 0.0), length=tuple(case.box_length),
                    periodic=tuple(case.periodic))
    return "R3 (2-D lattice)", geometry, particles["position"], particles["diameter"]


def box_configuration(per_side=100, cells=64, length=0.02):
    """A simple-cubic lattice of per_side^3 particles filling a cubic box of cells^3 cells,
    jittered so that the particles sample every in-cell offset."""
    rng = np.random.default_rng(0)
    s = length / per_side
    i = np.arange(per_side)
    grid = np.stack(np.meshgrid(i, i, i, indexing="ij"), axis=-1).reshape(-1, 3)
    position = (grid + 0.5 + rng.uniform(-0.25, 0.25, grid.shape)) * s
    geometry = dict(cells=(cells,) * 3, lo=(0.0, 0.0, 0.0), length=(length,) * 3,
                    periodic=(False, True, True))
    diameter = np.full(len(position), 0.8 * s)
    return f"3-D box ({per_side}^3 particles, {cells}^3 cells)", geometry, position, diameter


def measure(name, geometry, position, diameter, repeats):
    dx = geometry["length"][0] / geometry["cells"][0]
    n = len(position)
    volume = np.pi / 6.0 * diameter**3
    five = np.column_stack([volume, np.random.default_rng(1).normal(size=(n, 4))])
    three = np.ascontiguousarray(five[:, :3])
    record = dict(name=name, particles=n, cells=list(geometry["cells"]), kernels={})
    kernels = {}
    for kernel in ("tensor", "radial"):
        start = time.perf_counter()
        m = _core.Mollifier(geometry["cells"], geometry["lo"], geometry["length"], geometry["periodic"], dx,
                            kernel=kernel)
        kernels[kernel] = m
        total = m.scatter(position, volume).sum() * m.cell_volume
        record["kernels"][kernel] = dict(
            construction_seconds=time.perf_counter() - start, table_megabytes=m.table_bytes / 1e6,
            cells_per_particle=m.slot_count, threads={},
            volume_conservation_relative_error=abs(total - volume.sum()) / volume.sum())
    previous = _core.max_threads()
    for threads in (1, 2):
        _core.set_threads(threads)
        best = {k: [np.inf, np.inf] for k in kernels}
        for _ in range(repeats):  # alternated: the drift falls on both kernels
            for kernel, m in kernels.items():
                best[kernel][0] = min(best[kernel][0], m.time_scatter(position, three, 1, 1))
                best[kernel][1] = min(best[kernel][1], m.time_scatter(position, five, 5, 1))
        for kernel, (one, all_five) in best.items():
            record["kernels"][kernel]["threads"][threads] = dict(
                scatter_seconds=one, scatter5_seconds=all_five, scatter_ns_per_particle=one / n * 1e9,
                scatter5_ns_per_particle=all_five / n * 1e9)
    _core.set_threads(previous)
    sample = position[np.random.default_rng(2).choice(n, 20, replace=False)]
    record["kernels"]["radial"]["direct_quadrature_seconds_per_particle"] = kernels["radial"].time_direct(sample)
    return record


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    results = dict(machine=platform.processor() or platform.machine(), cpu_count=os.cpu_count(),
                   max_threads=_core.max_threads(), configurations=[])
    for build in (r3_configuration, box_configuration):
        record = measure(*build(), repeats=args.repeats)
        results["configurations"].append(record)
        print(f"{record['name']}: {record['particles']} particles")
        for kernel, k in record["kernels"].items():
            print(f"  {kernel}: table {k['table_megabytes']:.1f} MB, built in {k['construction_seconds']:.2f} s, "
                  f"{k['cells_per_particle']} cells per particle, volume error {k['volume_conservation_relative_error']:.1e}")
            for threads, t in k["threads"].items():
                ratio = t["scatter5_seconds"] / record["kernels"]["radial"]["threads"][threads]["scatter5_seconds"]
                print(f"    {threads} thread(s): scatter {t['scatter_seconds'] * 1e3:8.2f} ms "
                      f"({t['scatter_ns_per_particle']:6.1f} ns/particle), scatter5 {t['scatter5_seconds'] * 1e3:8.2f} ms "
                      f"({t['scatter5_ns_per_particle']:6.1f} ns/particle, {ratio:.2f} of radial)")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=2)


if __name__ == "__main__":
    main()
