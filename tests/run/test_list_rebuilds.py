"""A run warns once when the neighbour list is rebuilt on most steps (one fast particle travels
more than half the skin per step) and names a skin; the skin it names keeps each list for two
steps or more and removes the warning (src/fluidbed/simulation/list_rebuilds.py)."""

import logging

import numpy as np
import pytest

from fluidbed import Case, Simulation
from fluidbed.simulation.list_rebuilds import suggested_skin

STEPS = 400


def one_fast_particle(*overrides):
    """demo-2d without gas, its top particle shot upwards at 2.2 m/s: 0.22 d_p per step (CFL_p,
    dt = 2.1e-5 s, d_p = 2.1e-4 m), above half of the default skin of 0.3 d_p."""
    sim = Simulation(Case.load("demo-2d", ["analysis.enabled=false", "gas.enabled=false", *overrides]))
    top = int(np.argmax(sim.particles.position[:, 0]))
    sim.particles.velocity[top] = [2.2, 0.0, 0.0]
    return sim


def rebuild_warnings(caplog):
    return [r.getMessage() for r in caplog.records if "neighbour list was rebuilt" in r.getMessage()]


def run_counting_builds(sim, caplog):
    builds = sim._core.list_builds
    with caplog.at_level(logging.WARNING, logger="fluidbed"):
        sim.run(steps=STEPS, progress=False)
    return sim._core.list_builds - builds


def test_a_list_rebuilt_every_step_is_warned_of(caplog):
    sim = one_fast_particle()
    assert run_counting_builds(sim, caplog) > 0.9 * STEPS  # the fast particle's travel forces them
    (message,) = rebuild_warnings(caplog)  # once
    assert "numerics.neighbor_skin = 0.3 d_p" in message and "numerics.neighbor_skin = 0.55" in message


def test_the_named_skin_keeps_each_list_for_two_steps(caplog):
    sim = one_fast_particle("numerics.neighbor_skin=0.55")
    assert run_counting_builds(sim, caplog) <= 0.5 * STEPS
    assert rebuild_warnings(caplog) == []


@pytest.mark.parametrize("travel, skin, expected", [(0.22, 0.3, 0.55), (0.05, 0.3, 0.35), (0.2, 0.3, 0.5)])
def test_the_suggested_skin(travel, skin, expected):
    assert suggested_skin(travel, skin) == pytest.approx(expected)
