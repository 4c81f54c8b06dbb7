"""A bed settling under gravity on the bottom wall (paper stiffness rule, Eq. 21)."""

import math

import numpy as np
import pytest

from fluidbed import Case, Simulation


@pytest.mark.parametrize("dimension", [2, 3])
def test_settled_bed(dimension):
    s = 2.1e-4 * (math.pi / 2.4) ** (1 / 3)  # lattice spacing at solid fraction 0.4
    length = [0.012, 10 * s] if dimension == 2 else [0.008, 7 * s, 7 * s]  # lattice fills the width
    cells = [24, 6] if dimension == 2 else [16, 4, 4]
    case = Case.from_dict({
        "name": "settle", "domain": {"dimension": dimension, "length": length, "cells": cells},
        "particles": {"initial": {"height": 0.0092 if dimension == 2 else 0.005}},
        "gas": {"enabled": False}, "time": {"end_time": 0.15}})
    sim = Simulation(case)
    rows = case.lattice_sites[0]
    sim.run(progress=False)
    P = sim.particles
    x = P.position
    # nearly at rest: kinetic energy small against the potential energy of a one-diameter drop.
    # (Not zero: a frictionless column bouncing on the wall as a whole is damped only by the
    # wall dashpot, whose Eq. 15 uses one particle's mass, so this mode decays slowly.)
    assert sim.kinetic_energy() < 0.05 * P.count * case.particle_mass * 9.81 * case.particles.diameter
    assert np.all((x >= 0) & (x <= np.array(case.box_length)))
    # the wall carries the weight of the whole column above it: delta = rows m g / k (Eq. 14)
    static = rows * case.particle_mass * 9.81 / case.particles.stiffness / case.particles.diameter
    overlap = sim.diagnostics["max_overlap_ratio"][-1]
    print(f"max compression {overlap:.4g} d_p, static estimate {static:.4g} d_p")
    assert static / 2 < overlap < 2 * static
    assert overlap < 0.1
    # bed height consistent with the particle count at a plausible (loose to dense) packing
    d = case.particles.diameter
    height = np.quantile(x[:, 0], 0.99) + d / 2
    area = np.prod(case.box_length[1:])
    solid_fraction = P.count * math.pi / 6 * d**3 / (area * height)
    print(f"bed height {height:.4g} m, solid fraction {solid_fraction:.3f}")
    assert 0.40 < solid_fraction < 0.56
