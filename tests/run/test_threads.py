"""A coupled run gives the same bits on 1 and 2 threads, above the size where the kernels and
the gas's sums run threaded (threaded_bed.py): element-wise kernels write each output from one
index, the mollifier's tiles add in a fixed order, and every sum is cut into fixed blocks merged
in order (cpp/core/reduce.hpp)."""

import pytest

from fluidbed import Simulation, _core

from threaded_bed import STEPS, assert_same_state, kept_thread_count, shaken, threaded_bed


@pytest.mark.parametrize("dimension", [3, 2])
def test_coupled_run_does_not_depend_on_thread_count(dimension):
    runs = []
    with kept_thread_count():
        for threads in (1, 2):
            case = threaded_bed(threads, dimension)
            sim = Simulation(case, particles=shaken(case))
            assert _core.max_threads() == threads
            assert sim.particles.count > 4096 and sim.coupling.gas.volume_fraction.size > 4096
            sim.run(steps=STEPS, progress=False)
            runs.append(sim)
    assert runs[1]._core.list_builds > 2 and runs[1]._core.sorts > 2  # rebuilt and re-sorted
    assert_same_state(runs[0], runs[1])
