"""Minimum fluidization: the pressure drop across a bed against the inlet velocity.

Below U_mf the bed is fixed and the pressure drop is the drag of the gas through it; above, the
bed floats and the pressure drop levels at its weight per area (buoyancy included). Both are
compared with values computed here, independently of the package's drag code: the Beetstra
drag (Eq. 12) at the settled bed's packing, measured from the particle positions. Eq. 22
assumes the loose packing eps_mf = 1 - pi/6, while a settled bed packs denser, so both
velocities are reported.
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from fluidbed import Case, Simulation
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
    return {"position": sim.wrapped_position(), "velocity": np.zeros((sim.particles.count, 3))}


def beetstra(eps, re):
    """Beetstra's F(eps_f, Re_p) (Eq. 12), with F = 1 for Stokes drag on an isolated sphere."""
    phi = 1.0 - eps
    return (10 * phi / eps**2 + eps**2 * (1 + 1.5 * math.sqrt(phi))
            + 0.413 * re / (24 * eps**2) * (1 / eps + 3 * eps * phi + 8.4 * re**-0.343)
            / (1 + 10 ** (3 * phi) * re ** (-0.5 - 2 * phi)))


def fixed_bed_pressure_drop(U, eps, count, case):
    """Pressure drop across a fixed, uniform bed of `count` particles at gas fraction eps.

    In steady flow through particles at rest, the gas momentum balance (Eq. 2 with the
    exchange of Eq. 7, which carries V_p div(tau) as well as the drag) gives
    -dp/dx - rho_f g = n f_drag / eps: each particle contributes f_drag / eps to the pressure
    drop times area, with f_drag = 3 pi mu d eps F u (Eq. 11), u = U / eps the interstitial
    speed and Re_p = rho_f d u / mu (Eq. 13)."""
    g, d = case.gas, case.particles.diameter
    u = U / eps
    re = g.density * d * u / g.viscosity
    area = case.box_length[1] * case.box_length[2]
    return count * 3 * math.pi * g.viscosity * d * beetstra(eps, re) * u / area


def settled_gas_fraction(position, case):
    """The packing of the settled bed from the particle centres alone: a uniform bed of height H
    on the wall has its centres spread evenly between d/2 and H - d/2, so H = 2 mean(x)."""
    height = 2.0 * position[:, 0].mean()
    area = case.box_length[1] * case.box_length[2]
    return 1.0 - len(position) * math.pi / 6 * case.particles.diameter**3 / (area * height)


def pressure_drop(settled, velocity, end_time, average_from):
    """Mean pressure drop over [average_from, end_time] (a fixed bed is steady within
    milliseconds; a floating one first rises as a plug, then oscillates: average over 0.2 s)."""
    sim = Simulation(case_with(gas={"inlet_velocity": velocity}), particles=settled)
    sim.run(end_time=end_time, progress=False)
    d = sim.coupling_diagnostics
    late = d["time"] > average_from
    return d["pressure_drop"][late].mean(), d["bed_weight"][0]


def test_pressure_drop_rises_then_levels_at_the_bed_weight(settled, capsys):
    case = case_with()
    p, g = case.particles, case.gas
    count = len(settled["position"])
    eps_bed = settled_gas_fraction(settled["position"], case)
    area = case.box_length[1] * case.box_length[2]
    weight = count * math.pi / 6 * p.diameter**3 * (p.density - g.density) * case.physics.gravity / area
    # U*: where the Beetstra drag at the settled packing carries the bed's weight
    u_star = brentq(lambda U: fixed_bed_pressure_drop(U, eps_bed, count, case) - weight, 1e-6, 5.0)
    u_eq22 = minimum_fluidization_velocity(p.diameter, p.density, g.density, g.viscosity)
    fractions = [0.3, 0.6, 1.5, 2.0]
    rows = [pressure_drop(settled, f * u_star, *((0.02, 0.01) if f < 1 else (0.3, 0.1))) for f in fractions]
    assert rows[0][1] == pytest.approx(weight, rel=1e-12)  # the diagnostics' weight is the same
    expected = [fixed_bed_pressure_drop(f * u_star, eps_bed, count, case) for f in fractions]
    with capsys.disabled():
        print(f"\n  settled bed eps = {eps_bed:.3f}: Beetstra drag carries the weight at U* = {u_star:.4f} m/s; "
              f"Eq. 22 (eps = 0.476) gives {u_eq22:.4f} m/s")
        for f, (dp, _), e in zip(fractions, rows, expected):
            print(f"  U = {f:.2f} U*: pressure drop / weight = {dp / weight:.4f}"
                  + (f", Beetstra {e / weight:.4f}" if f < 1 else ""))
    low = [(f, dp, e) for f, (dp, _), e in zip(fractions, rows, expected) if f < 1]
    # fixed bed: the pressure drop is the Beetstra drag at the settled packing within 3 % (a
    # 1 % error in eps_f moves it by 4 %); both points, so also linear through the origin
    for _, dp, e in low:
        assert dp == pytest.approx(e, rel=0.03)
    # floating bed: the pressure drop is its weight per area within 1 %
    for f, (dp, _) in zip(fractions, rows):
        if f > 1:
            assert dp / weight == pytest.approx(1.0, abs=0.01)
    # break: where the measured fixed-bed line reaches the weight, within 3 % of U*
    slope = low[1][1] / (low[1][0] * u_star)
    assert weight / slope == pytest.approx(u_star, rel=0.03)
