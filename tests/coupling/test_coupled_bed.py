"""The coupled solver on a small 2-D bed: conservation, and a bed that bubbles and expands."""

import numpy as np
import pytest

from fluidbed import Case, Simulation


def small_bed(**sections):
    data = {"name": "small-bed",
            "domain": {"dimension": 2, "length": [0.03, 0.006], "cells": [76, 15]},  # dx = 1.86 d_p
            "particles": {"initial": {"height": 0.01}},
            "gas": {"inlet_velocity_factor": 5.0},
            "time": {"end_time": 0.0}}
    for name, values in sections.items():
        data.setdefault(name, {}).update(values)
    return Case.from_dict(data)


def test_coupled_step_conserves_particles_gas_mass_and_exchanged_momentum():
    sim = Simulation(small_bed())
    n0 = sim.particles.count
    gas = sim.coupling.gas
    cell_volume = sim.coupling.cell_volume
    for _ in range(40):
        sim.run(steps=sim.step_unit, progress=False)
        # the gas receives what the particles received (Eq. 7), to round-off: the explicit part
        # of the force and the drag coefficients (the gas multiplies these by its new velocity)
        to_gas = np.array([gas.interphase_force[c].sum() * cell_volume for c in range(3)])
        scale = np.abs(sim.coupling.explicit_total).max()
        assert np.allclose(to_gas, sim.coupling.explicit_total, rtol=0, atol=1e-12 * scale)
        for c in range(2):  # y is periodic, x bounded: both conserve the total
            assert gas.interphase_coefficient[c].sum() * cell_volume == pytest.approx(sim.coupling.coefficient_total, rel=1e-12)
        # gas volume: inflow = outflow + storage (the particles' volume change), to round-off
        assert abs(gas.inflow_rate - gas.outflow_rate - gas.storage_rate) < 1e-12 * gas.inflow_rate
    assert sim.particles.count == n0
    assert np.all((sim.particles.position >= 0) & (sim.particles.position <= np.array(sim.case.box_length)))
    # the mollified solid volume is the particles' volume
    solid = (1 - gas.volume_fraction).sum() * cell_volume
    assert solid == pytest.approx(sim.coupling.particle_volumes().sum(), rel=1e-12)


def test_bed_at_five_umf_bubbles_and_expands():
    case = small_bed()
    sim = Simulation(case)
    h0 = np.quantile(sim.particles.position[:, 0], 0.99)
    n0 = sim.particles.count
    max_void = 0.0
    while sim.time < 0.25:
        sim.run(steps=50 * sim.step_unit, progress=False)
        eps = sim.coupling.gas.volume_fraction[:, :, 0]
        height = np.quantile(sim.particles.position[:, 0], 0.99)
        rows = (np.arange(case.cells[0]) + 0.5) * case.box_length[0] / case.cells[0] < 0.8 * height
        max_void = max(max_void, eps[rows].max())
    diag = sim.coupling_diagnostics
    print(f"max eps in the bed {max_void:.3f}, mean bed height {diag['bed_height'].mean():.4g} m (H0 {h0:.4g} m)")
    assert max_void > 0.85
    assert diag["bed_height"][len(diag["bed_height"]) // 2:].mean() > h0
    assert sim.particles.count == n0
