"""A coupled 3-D bed above the parallel dispatcher's threshold (cpp/core/parallel.hpp: a loop of
more than 4,096 items runs threaded): 5,616 particles and 96 x 64 x 8 = 49,152 cells, whose
6,144 grid lines also make the gas's sums (for_each_reduce over lines, cpp/core/reduce.hpp)
run threaded."""

import contextlib

import numpy as np

from fluidbed import Case, _core
from fluidbed.simulation.initial import lattice_particles

DX = 0.15 / 384
STEPS = 60  # 12 gas steps


def threaded_bed(threads, dimension=3):
    """dimension 2: a layer of 96 x 64 cells (96 grid lines of 64 cells: threaded by their
    cells, for_each_run) and 5,616 particles."""
    domain = ({"dimension": 3, "length": [96 * DX, 64 * DX, 8 * DX], "cells": [96, 64, 8]} if dimension == 3 else
              {"dimension": 2, "length": [96 * DX, 64 * DX], "cells": [96, 64]})
    return Case.from_dict({
        "name": "threaded-bed", "analysis": {"enabled": False}, "domain": domain,
        "particles": {"initial": {"height": 0.001 if dimension == 3 else 0.012, "jitter": 0.5}},
        "numerics": {"threads": threads},
        "output": {"snapshot_interval": 0, "checkpoint_interval": 0},
        "time": {"end_time": 0.0}})


def shaken(case):
    """The lattice with random velocities of 0.1 m/s: the particles collide from the first step
    and travel a skin in a few steps, so the lists are rebuilt and re-sorted along the run."""
    start = lattice_particles(case)
    start["velocity"] = np.random.default_rng(1).normal(0.0, 0.1, start["position"].shape)
    return start


@contextlib.contextmanager
def kept_thread_count():
    """A case's numerics.threads sets the core's thread count for the process: restore it."""
    previous = _core.max_threads()
    try:
        yield
    finally:
        _core.set_threads(previous)


def assert_same_state(a, b):
    """Particles (by id) and every gas field, bit for bit."""
    assert a.step == b.step and a.time == b.time
    for name in ("position", "velocity"):
        assert np.array_equal(a.particles.sorted_by_id(name), b.particles.sorted_by_id(name)), name
    gas_a, gas_b = a.coupling.gas, b.coupling.gas
    for c in range(3):
        assert np.array_equal(gas_a.superficial_velocity[c], gas_b.superficial_velocity[c]), c
    assert np.array_equal(gas_a.pressure, gas_b.pressure)
    assert np.array_equal(gas_a.volume_fraction, gas_b.volume_fraction)
