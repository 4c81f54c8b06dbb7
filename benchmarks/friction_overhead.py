"""Frictional DEM's cost per particle without contacts: the 3-D workload's lattice (bench/dem.py)
on NL x NL x NH sites with gravity off, so nothing touches and each step is the sweeps' and the
integrator's own work. Small beds fit in cache, which leaves the memory traffic out.

    python benchmarks/friction_overhead.py NL NH FRICTION STEPS [THREADS]

prints sites, particles and particle-steps per second (100 warm-up steps first).
"""

import math
import sys
import time

from fluidbed import _core
from fluidbed.bench import dem
from fluidbed.case import Case
from fluidbed.simulation import Simulation


def lattice_case(lateral: int, height_sites: int, friction: float) -> Case:
    spacing = dem.D * (math.pi / 2.4) ** (1 / 3)
    side, height = lateral * spacing, height_sites * spacing + 1e-12
    cells = [max(4, height_sites // 2), max(4, 45 * lateral // 100), max(4, 45 * lateral // 100)]
    particles = {"diameter": dem.D, "density": dem.RHO, "restitution": 0.9, "stiffness": dem._stiffness(),
                 **dem._friction_keys(friction), "initial": {"height": height}}
    return Case.from_dict({"name": "friction-overhead",
                           "domain": {"dimension": 3, "length": [1.1 * height, side, side], "cells": cells},
                           "particles": particles, "gas": {"enabled": False}, "physics": {"gravity": 0.0},
                           "time": {"time_step": dem.DT, "integrator": "verlet", "end_time": 0.0}})


def main(argv) -> None:
    lateral, height_sites, friction, steps = int(argv[0]), int(argv[1]), float(argv[2]), int(argv[3])
    _core.set_threads(int(argv[4]) if len(argv) > 4 else 1)
    sim = Simulation(lattice_case(lateral, height_sites, friction))
    sim._core.advance(100)
    start = time.perf_counter()
    sim._core.advance(steps)
    seconds = time.perf_counter() - start
    print(lateral, height_sites, friction, sim.particle_count, f"{sim.particle_count * steps / seconds:.3e}")


if __name__ == "__main__":
    main(sys.argv[1:])
