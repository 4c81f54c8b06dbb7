"""The coupled solver on small 2-D beds: conservation, and a bed that bubbles and expands."""

import numpy as np
import pytest

from fluidbed import Case, Simulation
from fluidbed.analysis.bubbles import identify_bubbles
from fluidbed.analysis.correlations import (bubble_rise_velocity, cell_catchment_area, darton_bubble_diameter,
                                            minimum_fluidization_velocity)
from fluidbed.analysis.grid import Grid
from fluidbed.analysis.tracking import BubbleTracker, rise_velocities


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


def bubbling_bed(**sections):
    """A 2-D bed 30 cells (51 d_p) wide at 4 U_mf."""
    sections = {"domain": {"length": [0.03, 30 * 0.03 / 76], "cells": [76, 30]},
                "particles": {"initial": {"height": 0.008}}, "gas": {"inlet_velocity_factor": 4.0}} | sections
    return small_bed(**sections)


def bubble_statistics(case, start=0.05, end=0.25):
    """Bubbles identified (§5.4.1) and tracked every 10 gas steps over [start, end]."""
    sim = Simulation(case)
    grid = Grid(lo=[0, 0, 0], length=case.box_length, cells=case.cells, periodic=case.periodic)
    dx = grid.spacing[0]
    tracker = BubbleTracker(grid, max_distance=2 * dx, fixed_distance=True)
    out = {"h0": np.quantile(sim.particles.position[:, 0], 0.99), "count0": sim.particles.count, "dx": dx}
    diameter, height, surface = [], [], []
    while sim.time < end:
        sim.run(steps=10 * sim.step_unit, progress=False)
        if sim.time < start:  # the start-up: the lattice lifts as a plug, then breaks up
            continue
        bubbles = identify_bubbles(np.array(sim.coupling.gas.volume_fraction), grid, time=sim.time)
        tracker.update(sim.time, bubbles)
        resolved = bubbles.equivalent_diameter >= 2 * dx  # a few cells across: a meaningful size
        diameter += list(bubbles.equivalent_diameter[resolved])
        height += list(bubbles.centre[resolved, 0])
        surface += [np.quantile(sim.particles.position[:, 0], 0.99)] * int(resolved.sum())
    out["diameter"], out["height"], out["surface"] = np.array(diameter), np.array(height), np.array(surface)
    u_mf = minimum_fluidization_velocity(case.particles.diameter, case.particles.density,
                                         case.gas.density, case.gas.viscosity)
    out["darton"] = darton_bubble_diameter(out["height"], case.gas.inlet_velocity, u_mf,
                                           cell_catchment_area(grid.spacing, grid.dimension))
    tracks = [t for t in tracker.tracks if len(t) >= 5]
    rise = rise_velocities(tracks, grid)
    out["rise_velocity"] = rise["rise_velocity"]
    out["eq33"] = bubble_rise_velocity(np.median(rise["equivalent_diameter"]), case.physics.gravity) \
        if len(tracks) else np.nan
    out["net_rise"] = np.array([t.centres[-1][0] - t.centres[0][0] for t in tracks])
    out["bed_height"] = sim.coupling_diagnostics["bed_height"]
    out["count"] = sim.particles.count
    return out


def test_bed_at_four_umf_bubbles_and_expands():
    """Bubbles form, rise and grow as fluidization correlations say: the analysis of §5.4.1
    (eps_f > 0.85, regions touching the freeboard excluded) must find bubbles a few cells
    across inside the bed, of the size of Darton's correlation (Eq. 34) at their height, rising
    at the speed of Eq. 33. With one-way coupling eps_f stays 1 and no bubble is found.
    The bed is chaotic, so the bounds are set from nine runs (four onset seeds, 3.8-4.2 U_mf):
    the ranges seen there are given with each."""
    s = bubble_statistics(bubbling_bed())
    dx, diameter = s["dx"], s["diameter"]
    print(f"{len(diameter)} resolved bubbles, mean D_e {diameter.mean():.2e} m against Darton "
          f"{s['darton'].mean():.2e} m; {len(s['net_rise'])} tracks, median rise velocity "
          f"{np.median(s['rise_velocity']):.3f} m/s against Eq. 33 {s['eq33']:.3f} m/s; "
          f"highest net rises / dx {np.sort(s['net_rise'] / dx)[-3:]}; mean bed height "
          f"{s['bed_height'].mean():.4g} m (H0 {s['h0']:.4g} m)")
    # bubbles a few cells across, in 190 samples, each below the bed surface of its sample
    # (seen 153-278 sightings)
    assert len(diameter) >= 100
    assert np.all(s["height"] < s["surface"])
    # their size: Darton's mean diameter at the same heights, within 50 % (seen 0.82-1.12)
    assert diameter.mean() / s["darton"].mean() == pytest.approx(1.0, abs=0.5)
    # rising: the median rise velocity is that of Eq. 33 within 50 % (seen 0.75-1.10), and a
    # bubble crosses half the initial bed height (10 dx = 4 mm; seen 1-4 such tracks)
    assert np.median(s["rise_velocity"]) / s["eq33"] == pytest.approx(1.0, abs=0.5)
    assert np.count_nonzero(s["net_rise"] >= 10 * dx) >= 1
    # the bed expands (seen 2.0-2.4 H0) and keeps its particles
    assert s["bed_height"][len(s["bed_height"]) // 2:].mean() > 1.5 * s["h0"]
    assert s["count"] == s["count0"]
