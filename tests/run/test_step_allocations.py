"""A coupled time step allocates nothing: its workspaces are kept between steps (issue: one launch
layer over workspaces allocated once). The core counts its heap allocations
(cpp/core/allocation_count.hpp); after a first chunk has sized every workspace, a second chunk
of the same length, neighbour-list rebuilds and re-sorts included, allocates none."""

import pytest

from fluidbed import Case, Simulation, _core


@pytest.mark.parametrize("name, settings", [
    ("demo-2d", ["time.integrator='verlet'"]),
    ("demo-2d", ["time.integrator='rk2'"]),
    ("bidisperse-3d", []),
], ids=["2d-verlet", "2d-rk2", "bidisperse-3d"])
def test_a_chunk_of_coupled_gas_steps_allocates_nothing(name, settings):
    case = Case.load(name, ["output.snapshot_interval=0", "output.checkpoint_interval=0", "analysis.enabled=false",
                            *settings])
    sim = Simulation(case)
    step = sim.coupling._step
    step.advance(sim.step_unit * 60)
    step.take_records()
    builds = sim._core.list_builds
    before = _core.heap_allocations()
    step.advance(sim.step_unit * 60)
    assert _core.heap_allocations() - before == 0
    assert sim._core.list_builds > builds  # the lists were rebuilt within the chunk


def test_the_count_sees_the_core_allocate():
    before = _core.heap_allocations()
    Simulation(Case.load("demo-2d", ["analysis.enabled=false", "output.snapshot_interval=0"]))
    assert _core.heap_allocations() - before > 10
