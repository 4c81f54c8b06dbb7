"""Profiles of synthetic fields with known mean, variance and correlation; bed height."""

import numpy as np
import pytest

from fluidbed.analysis.bed_height import BedHeightSeries, bed_height
from fluidbed.analysis.grid import Grid
from fluidbed.analysis.statistics import GasProfileAccumulator, ParticleProfileAccumulator

NX, NY = 6, 8
GRID = Grid(lo=[0, 0, 0], length=[0.06, 0.08, 0.01], cells=[NX, NY, 1])
x = GRID.centres(0)
MEAN_EPS = 0.5 + 2 * x  # known profiles
SIGMA = 0.05 + x
MEAN_U = 1.0 - 3 * x
C, D = 0.2, 0.1  # u' = C xi + D zeta with xi, zeta orthogonal balanced +-1 patterns
XI = np.array([1, 1, -1, -1, 1, 1, -1, -1], float)
ZETA = np.array([1, -1, 1, -1, 1, -1, 1, -1], float)


def synthetic(sample):
    # the patterns roll with the sample so that every cell sees every value
    xi, zeta = np.roll(XI, sample), np.roll(ZETA, sample)
    eps = MEAN_EPS[:, None] + SIGMA[:, None] * xi[None, :]
    u = np.zeros((NX, NY, 1, 3))
    u[..., 0, 0] = MEAN_U[:, None] + C * xi + D * zeta
    u[..., 0, 1] = 0.3 * zeta  # cross-stream: mean 0, rms 0.3
    return eps[..., None], u


def test_exact_moments_of_balanced_field():
    acc = GasProfileAccumulator(GRID, start_time=1.0)
    for s in range(8):
        acc.add(1.0 + s, *synthetic(s))
    assert acc.add(0.5, *synthetic(0)) is False  # before the start time: ignored
    p = acc.profiles()
    assert p["samples"] == 8
    np.testing.assert_allclose(p["volume_fraction_mean"], MEAN_EPS, rtol=1e-12)
    np.testing.assert_allclose(p["volume_fraction_rms"], SIGMA, rtol=1e-9)
    np.testing.assert_allclose(p["gas_velocity_mean"][:, 0], MEAN_U, rtol=1e-12)
    np.testing.assert_allclose(p["gas_velocity_mean"][:, 1], 0.0, atol=1e-14)
    np.testing.assert_allclose(p["gas_velocity_rms"][:, 0], np.hypot(C, D), rtol=1e-9)
    np.testing.assert_allclose(p["gas_velocity_rms"][:, 1], 0.3, rtol=1e-9)
    np.testing.assert_allclose(p["volume_fraction_gas_velocity_correlation"][:, 0], SIGMA * C,
                               rtol=1e-9)
    np.testing.assert_allclose(p["superficial_velocity_mean"][:, 0], MEAN_EPS * MEAN_U + SIGMA * C,
                               rtol=1e-12)


def test_conditioned_axial_velocity():
    # eps = 0.65 -+ 0.1 with the xi pattern: thresholds 0.6 / 0.7 split the two populations,
    # whose axial velocities average MEAN_U -+ C (the zeta part cancels in each)
    acc = GasProfileAccumulator(GRID, low_threshold=0.6, high_threshold=0.7)
    for s in range(4):
        _, u = synthetic(s)
        eps = 0.65 + 0.1 * np.roll(XI, s)[None, :, None] * np.ones((NX, 1, 1))
        acc.add(float(s), eps, u)
    p = acc.profiles()
    np.testing.assert_allclose(p["gas_axial_velocity_low"], MEAN_U - C, rtol=1e-12)
    np.testing.assert_allclose(p["gas_axial_velocity_high"], MEAN_U + C, rtol=1e-12)


def test_random_field_statistics_and_convergence():
    rng = np.random.default_rng(1)
    g = Grid(lo=[0, 0, 0], length=[0.04, 0.1, 0.1], cells=[4, 32, 32])
    acc = GasProfileAccumulator(g, convergence_window=10)
    rho, s_eps, s_u = 0.6, 0.04, 0.3
    for s in range(40):
        xi, eta = rng.normal(size=(2, 4, 32, 32))
        eps = 0.7 + s_eps * xi
        u = np.zeros((4, 32, 32, 3))
        u[..., 0] = 0.5 + s_u * (rho * xi + np.sqrt(1 - rho**2) * eta)
        acc.add(s * 0.01, eps, u)
    p = acc.profiles()
    n = 40 * 32 * 32  # samples per layer: statistical errors ~ 1/sqrt(n) = 0.5 %
    np.testing.assert_allclose(p["volume_fraction_mean"], 0.7, atol=5 * s_eps / np.sqrt(n))
    np.testing.assert_allclose(p["volume_fraction_rms"], s_eps, rtol=0.03)
    np.testing.assert_allclose(p["gas_velocity_rms"][:, 0], s_u, rtol=0.03)
    np.testing.assert_allclose(p["volume_fraction_gas_velocity_correlation"][:, 0],
                               rho * s_eps * s_u, rtol=0.06)
    assert 0 < acc.convergence < 0.01  # stationary: profiles change little between windows


def test_particle_profiles_binned_by_height():
    rng = np.random.default_rng(2)
    edges = np.linspace(0, 0.1, 6)
    acc = ParticleProfileAccumulator(edges)
    for s in range(5):
        n = 4000
        pos = np.column_stack([rng.uniform(0, 0.1, n), rng.uniform(0, 0.1, (n, 2))])
        xi = rng.choice([-1.0, 1.0], n)
        vel = np.zeros((n, 3))
        vel[:, 0] = 10 * pos[:, 0] + 0.2 * xi  # mean rises with height
        vel[:, 2] = 0.05 * rng.choice([-1.0, 1.0], n)
        eps = 0.6 + 0.1 * xi
        acc.add(float(s), pos, vel, eps)
    p = acc.profiles()
    assert p["particle_count"].sum() == 5 * 4000
    np.testing.assert_allclose(p["particle_velocity_mean"][:, 0], 10 * p["height"], atol=0.02)
    np.testing.assert_allclose(p["particle_velocity_rms"][:, 2], 0.05, rtol=3e-3)
    # <eps' u_p'> = 0.1 * 0.2 plus the tiny within-bin correlation of xi with height: ~ 0.02
    np.testing.assert_allclose(p["volume_fraction_particle_velocity_correlation"][:, 0], 0.02, rtol=0.1)


def test_bed_height_99_percent():
    x = np.arange(1, 1001) * 1e-4  # 1000 particles at 0.1 mm ... 100 mm
    pos = np.column_stack([x, np.zeros((1000, 2))])
    rng = np.random.default_rng(0)
    pos = pos[rng.permutation(1000)]
    assert bed_height(pos) == pytest.approx(990e-4)  # 990 of 1000 lie at or below
    series = BedHeightSeries()
    for t, shift in enumerate((0.0, 0.01, -0.01, 0.02)):
        series.add(t, pos + [shift, 0, 0])
    s = series.summary(start_time=1)
    assert s["samples"] == 3
    assert s["mean"] == pytest.approx(0.099 + 0.02 / 3)
    assert s["min"] == pytest.approx(0.089) and s["max"] == pytest.approx(0.119)
