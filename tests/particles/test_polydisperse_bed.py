"""A bidisperse bed settled under gravity (no gas, frictionless): it packs as random close packings
do, and denser than a bed of one size.

The contact force acts from r_a + r_b + lambda, so each sphere packs as one of diameter d + lambda:
the solid fraction of those effective spheres is what the packing literature measures. One size
settles to random close packing, 0.64 (Scott & Kilgour 1969: 0.637); a mixture of diameters 2:1,
equal volumes of each, fills the large particles' gaps with small ones and packs denser, by
about 0.02 to 0.04 (binary random packings, e.g. Farr & Groot 2009)."""

import math

import numpy as np
import pytest

from fluidbed.case import Case
from fluidbed.simulation import Simulation

BIDISPERSE = ["particles.size_distribution.kind='discrete'", "particles.size_distribution.diameters=[2.8e-4, 1.4e-4]",
              "particles.size_distribution.fractions=[0.5, 0.5]", "particles.size_distribution.basis='mass'"]


def settled(tmp_path, *sizes):
    """A random packing at 0.2 in 10 mm of the demo-3d box, settled for 0.1 s (e = 0.5)."""
    case = Case.load("demo-3d").with_overrides([
        *sizes, "particles.initial.kind='random'", "particles.initial.solid_fraction=0.2",
        "particles.initial.height=0.01", "particles.restitution=0.5", "gas.enabled=false", "time.end_time=0.1",
        "time.integrator='verlet'", "analysis.enabled=false", f"output.directory='{tmp_path}'"])
    sim = Simulation(case)
    sim.run(progress=False)
    x, d = np.asarray(sim.particles.position), np.asarray(sim.particles.diameter)
    speed = np.linalg.norm(np.asarray(sim.particles.velocity), axis=1)
    top = np.percentile(x[:, 0] + 0.5 * d, 99)
    # the bulk, away from the floor's and the surface's layering
    lo, hi = 0.2 * top, 0.7 * top
    bulk = (x[:, 0] > lo) & (x[:, 0] < hi)
    L = case.box_length
    effective = np.sum(math.pi / 6 * (d[bulk] + case.particles.force_range) ** 3) / ((hi - lo) * L[1] * L[2])
    return effective, d, speed


def test_bidisperse_bed_packs_denser_than_one_size(tmp_path):
    mixture, d, speed = settled(tmp_path / "mixture", *BIDISPERSE)
    assert np.sqrt(np.mean(speed**2)) < 0.01  # at rest (it fell 6 mm at up to 0.3 m/s)
    # the bed holds the mass fractions asked for, to a particle per class
    large = d == 2.8e-4
    assert np.sum(d[large] ** 3) / np.sum(d**3) == pytest.approx(0.5, abs=2 * 2.8e-4**3 / np.sum(d**3))
    one_size, _, _ = settled(tmp_path / "one", "particles.diameter=1.87e-4")  # the mixture's d_32
    assert one_size == pytest.approx(0.64, abs=0.02)
    assert 0.655 < mixture < 0.70
    assert mixture - one_size > 0.015
