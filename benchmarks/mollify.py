"""Cost of the particle -> gas mollification (Eqs. 17-19): seconds per scatter (one scalar, e.g.
the solid volume) and per scatter3 (a vector, e.g. the interphase force), 1 and 2 threads, for
the R3 lattice (212,552 particles on 384 x 384 x 1 cells) and a 3-D box (100^3 particles on 64^3
cells); plus the cost of direct quadrature per particle, which the table replaces.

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
    start = time.perf_counter()
    m = _core.Mollifier(geometry["cells"], geometry["lo"], geometry["length"],
                        geometry["periodic"], dx)
    construct = time.perf_counter() - start
    n = len(position)
    volume = np.pi / 6.0 * diameter**3
    force = np.random.default_rng(1).normal(size=(n, 3))
    quantity = np.stack([volume, volume, volume], axis=1)
    record = dict(name=name, particles=n, cells=list(geometry["cells"]),
                  table_intervals=m.table_intervals, stencil_slots=m.slot_count,
                  table_megabytes=m.table_bytes / 1e6, construction_seconds=construct,
                  threads={})
    previous = _core.max_threads()
    for threads in (1, 2):
        _core.set_threads(threads)
        m.time_scatter(position, quantity, components=1, repeats=1)  # warm up
        scatter = min(m.time_scatter(position, quantity, components=1, repeats=1)
                      for _ in range(repeats))
        scatter3 = min(m.time_scatter(position, force, components=3, repeats=1)
                       for _ in range(repeats))
        record["threads"][threads] = dict(
            scatter_seconds=scatter, scatter3_seconds=scatter3,
            scatter_ns_per_particle=scatter / n * 1e9, scatter3_ns_per_particle=scatter3 / n * 1e9)
    _core.set_threads(previous)
    sample = position[np.random.default_rng(2).choice(n, 20, replace=False)]
    record["direct_quadrature_seconds_per_particle"] = m.time_direct(sample)
    total = m.scatter(position, volume).sum() * m.cell_volume
    record["volume_conservation_relative_error"] = abs(total - volume.sum()) / volume.sum()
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
        print(f"{record['name']}: {record['particles']} particles, table "
              f"{record['table_megabytes']:.1f} MB ({record['table_intervals']} intervals, "
              f"{record['stencil_slots']} slots), built in {record['construction_seconds']:.2f} s")
        for threads, t in record["threads"].items():
            print(f"  {threads} thread(s): scatter {t['scatter_seconds'] * 1e3:8.2f} ms "
                  f"({t['scatter_ns_per_particle']:6.1f} ns/particle), scatter3 "
                  f"{t['scatter3_seconds'] * 1e3:8.2f} ms ({t['scatter3_ns_per_particle']:6.1f} "
                  f"ns/particle)")
        print(f"  direct quadrature: {record['direct_quadrature_seconds_per_particle'] * 1e6:.1f} "
              f"us/particle (one thread); volume conservation error "
              f"{record['volume_conservation_relative_error']:.1e}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=2)


if __name__ == "__main__":
    main()
