"""gas.inlet_ramp_time: the inflow rises linearly from 0 to U_in, and the gas carries it."""

import numpy as np
import pytest

from fluidbed import Case, Simulation
from fluidbed.errors import CaseError


def ramped_bed(ramp, *settings):
    return Case.load("demo-2d", [f"gas.inlet_ramp_time={ramp}", "output.snapshot_interval=0",
                                 "output.checkpoint_interval=0", "analysis.enabled=false", *settings])


def test_the_inflow_follows_the_ramp_and_continuity_carries_it_through_the_bed():
    case = ramped_bed(0.004)
    sim = Simulation(case)
    gas = sim.coupling.gas
    column_area = case.box_length[1] * case.box_length[2]
    for _ in range(12):  # 60 particle steps of 2.1e-5 s each gas step: past the 4 ms ramp
        sim.run(steps=sim.step_unit * 5, progress=False)
        expected = case.gas.inlet_velocity * min(1.0, sim.time / 0.004)
        assert gas.inflow_rate == pytest.approx(expected * column_area, rel=1e-12)
        assert np.allclose(gas.superficial_velocity[0][0], expected, rtol=1e-12, atol=0)
        # every cell satisfies Eq. 2 (div U = -d eps/dt) to round-off while the inflow changes
        dx = case.box_length[0] / case.cells[0]
        assert np.abs(np.asarray(gas.continuity_residual)).max() < 1e-12 * case.gas.inlet_velocity / dx
    assert sim.time > 0.004


def test_without_the_particles_the_gas_rises_through_the_box_at_the_ramped_velocity():
    """One-way coupling (eps_f = 1): continuity makes every horizontal face carry U_in t / T."""
    case = ramped_bed(0.01, "gas.coupling='one_way'")
    sim = Simulation(case)
    sim.run(steps=sim.step_unit * 50, progress=False)
    expected = case.gas.inlet_velocity * sim.time / 0.01
    assert 0.4 < sim.time / 0.01 < 0.6
    fluxes = sim.coupling.gas.superficial_velocity[0].sum(axis=(1, 2)) / np.prod(case.cells[1:])
    assert np.allclose(fluxes, expected, rtol=1e-10, atol=0)


@pytest.mark.parametrize("ramp", [-0.1, float("inf"), float("nan")])
def test_a_ramp_time_that_is_negative_or_not_finite_is_refused_with_its_key(ramp):
    with pytest.raises(CaseError, match="gas.inlet_ramp_time"):
        ramped_bed(ramp)
