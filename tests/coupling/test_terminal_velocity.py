"""A single particle settling in quiescent gas (Eqs. 6, 10-13) at the paper's d_p / dx."""

import math

import pytest
from scipy.optimize import brentq

from fluidbed import Case, Simulation, _core

D, RHO_F, MU, G = 2.1e-4, 1.13, 1.77e-5, 9.81
DX = 0.15 / 384  # the paper's grid: dx = 1.86 d_p


def terminal_velocity(rho_p):
    """Weight minus buoyancy balanced by the same drag law at eps_f -> 1."""
    volume = math.pi / 6 * D**3
    def balance(v):
        return _core.drag_beta("beetstra", "interstitial", RHO_F, MU, D, 1.0, v) * v - (rho_p - RHO_F) * volume * G
    vt = brentq(balance, 1e-9, 20.0)
    tau = rho_p * volume / _core.drag_beta("beetstra", "interstitial", RHO_F, MU, D, 1.0, vt)
    return vt, tau


def settle(rho_p, coupling, lateral_cells=4):
    vt, tau = terminal_velocity(rho_p)
    nx = int(math.ceil((1.3 * vt * 6 * tau + 0.004) / DX))
    case = Case.from_dict({
        "name": "terminal", "analysis": {"enabled": False},
        "domain": {"dimension": 3, "length": [nx * DX, lateral_cells * DX, lateral_cells * DX],
                   "cells": [nx, lateral_cells, lateral_cells]},
        "particles": {"density": rho_p, "initial": {"height": 0.001}},
        "gas": {"inlet_velocity": 0.0, "coupling": coupling, "density": RHO_F, "viscosity": MU},
        "time": {"time_step": 2e-5, "particle_substeps": 5}})
    sim = Simulation(case, particles={"position": [[nx * DX - 0.002, 0.37 * lateral_cells * DX, 0.61 * lateral_cells * DX]]})
    sim.run(end_time=6 * tau, progress=False)  # 1 - e^-6: within 0.25 % of terminal
    return -sim.particles.velocity[0, 0], vt


def test_one_way_settling_reaches_the_drag_law_terminal_velocity():
    v, vt = settle(rho_p=100.0, coupling="one_way")
    assert v == pytest.approx(vt, rel=0.01)


def test_two_way_settling_reaches_the_drag_law_terminal_velocity(capsys):
    """With two-way coupling the particle drags gas along, and in a closed column that gas must
    return upwards past the particle's periodic images: a narrow periodic box hinders the fall
    like a periodic array (O(d_p / L), as for Hasimoto's arrays). Measured v / v_t: 0.939, 0.976,
    0.990, 0.994 and 0.998 for 4, 8, 16, 24 and 32 lateral cells. What remains in a wide box,
    the particle sampling its own disturbance at d_p / dx = 0.54, is below 1 %."""
    v, vt = settle(rho_p=100.0, coupling="two_way", lateral_cells=24)
    with capsys.disabled():
        print(f"\n  two-way isolated particle, 24 x 24 lateral cells: v / v_t = {v / vt:.4f}")
    assert v == pytest.approx(vt, rel=0.01)
