"""Minimum fluidization: the pressure drop across a bed against the inlet velocity.

Below U_mf the bed is fixed and the pressure drop grows linearly with U (drag at low Re);
above, the bed floats and the pressure drop levels at its weight per area (buoyancy included).
The break must sit near the velocity at which the same drag law, at the settled bed's packing,
carries the weight: Eq. 22 assumes the loose packing eps_mf = 1 - pi/6, while a settled bed
packs denser, so both are reported.
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from fluidbed import Case, Simulation, _core
from fluidbed.analysis.correlations import minimum_fluidization_velocity

DX = 0.15 / 384
BED = {"name": "umf", "analysis": {"enabled": False},
       "domain": {"dimension": 2, "length": [48 * DX, 12 * DX], "cells": [48, 12]},
       "particles": {"initial": {"height": 0.008, "jitter": 0.5}}}


def case_with(**sections):
    data = {k: (dict(v) if isinstance(v, dict) else v) for k, v in BED.items()}
    for name, values in sections.items():
        data.setdefault(name, {}).update(values)
    return Case.from_dict(data)


@pytest.fixture(scope="module")
def settled():
    sim = Simulation(case_with(gas={"enabled": False}, time={"end_time": 0.06}))
    sim.run(progress=False)
    return {"position": np.array(sim.particles.position), "velocity": np.zeros((sim.particles.count, 3))}


def drag_carries_weight(eps, case):
    """U at which the drag on a fixed bed at gas fraction eps balances eps (rho_p - rho_f) V_p g."""
    g, p = case.gas, case.particles
    volume = math.pi / 6 * p.diameter**3
    def balance(U):
        w = U / eps
        beta = _core.drag_beta(g.drag_law, g.drag_reynolds, g.density, g.viscosity, p.diameter, eps, w)
        return beta * w - eps * (p.density - g.density) * volume * case.physics.gravity
    return brentq(balance, 1e-6, 5.0)


def pressure_drop(settled, velocity, end_time, average_from):
    """Mean pressure drop over [average_from, end_time] (a fixed bed is steady within
    milliseconds; a floating one first rises as a plug, then oscillates: average over 0.2 s)."""
    sim = Simulation(case_with(gas={"inlet_velocity": velocity}), particles=settled)
    sim.run(end_time=end_time, progress=False)
    d = sim.coupling_diagnostics
    late = d["time"] > average_from
    return d["pressure_drop"][late].mean(), d["bed_weight"][0], d["bed_volume_fraction"][late].mean(), sim


def test_pressure_drop_rises_then_levels_at_the_bed_weight(settled, capsys):
    case = case_with()
    first = Simulation(case, particles=settled)
    eps_bed = float(first.coupling_diagnostics_now()["bed_volume_fraction"])
    u_star = drag_carries_weight(eps_bed, case)
    u_eq22 = minimum_fluidization_velocity(case.particles.diameter, case.particles.density, case.gas.density,
                                           case.gas.viscosity)
    fractions = [0.3, 0.6, 1.5, 2.0]
    rows = [pressure_drop(settled, f * u_star, *((0.02, 0.01) if f < 1 else (0.3, 0.1)))[:3] for f in fractions]
    weight = rows[0][1]
    with capsys.disabled():
        print(f"\n  settled bed eps = {eps_bed:.3f}: drag carries the weight at U = {u_star:.4f} m/s; "
              f"Eq. 22 (eps = 0.476) gives {u_eq22:.4f} m/s")
        for f, (dp, w, eps) in zip(fractions, rows):
            print(f"  U = {f:.2f} U*: pressure drop / weight = {dp / w:.4f}, bed eps = {eps:.3f}")
    low = [dp for f, (dp, _, _) in zip(fractions, rows) if f < 1]
    # linear below: the two fixed-bed points lie on a line through the origin within 3 %
    assert low[1] / low[0] == pytest.approx(0.6 / 0.3, rel=0.03)
    # level above: the floating bed's pressure drop is its weight per area within 2 %
    for f, (dp, w, _) in zip(fractions, rows):
        if f > 1:
            assert dp / w == pytest.approx(1.0, abs=0.02)
    # break: where the fixed-bed line reaches the weight, within 10 % of U*
    slope = low[1] / (0.6 * u_star)
    assert weight / slope == pytest.approx(u_star, rel=0.10)
