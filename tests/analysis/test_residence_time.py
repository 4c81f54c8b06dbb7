"""Tracers in prescribed flows: uniform (t_res = H / u) and sheared (analytic distribution)."""

import numpy as np
from scipy import stats

from fluidbed.analysis.grid import Grid
from fluidbed.analysis.residence_time import (TracerCloud, conditional_mean, residence_time_pdf,
                                              residence_times)

GRID = Grid(lo=[0, 0, 0], length=[0.1, 0.04, 0.04 / 64], cells=[32, 64, 1])


def uniform(u, w=0.0):
    vel = np.zeros(GRID.cells + (3,))
    vel[..., 0] = u
    vel[..., 1] = w
    return vel


def run(cloud, velocity, eps=None, t_end=1.0, calls=50, per_call=40):
    times = np.linspace(0, t_end, calls + 1)
    for t0, t1 in zip(times[:-1], times[1:]):
        cloud.emit(t0, velocity, per_call, eps)
        cloud.advance(t0, t1, velocity, eps)


def test_uniform_flow_gives_h_over_u_exactly():
    u, height = 0.3, 0.0437  # height between two recorded levels: interpolation is exact too
    eps = np.full(GRID.cells, 0.7)
    cloud = TracerCloud(GRID, seed=1)
    run(cloud, uniform(u, w=0.05), eps)  # a lateral drift, across periodic edges
    t, path_eps = residence_times(cloud.results(), height)
    assert len(t) > 1000
    np.testing.assert_allclose(t, height / u, rtol=1e-6)  # float32 storage
    np.testing.assert_allclose(path_eps, 0.7, rtol=1e-6)
    top, _ = residence_times(cloud.results(), GRID.length[0])
    np.testing.assert_allclose(top, GRID.length[0] / u, rtol=1e-6)
    assert cloud.alive < 40 * 50  # tracers reaching the top are retired


def test_time_dependent_uniform_flow_second_order():
    # u(t) = a + b t over a call interval, given at both ends: Heun is exact for u linear in t
    cloud = TracerCloud(GRID, levels=[0.02, 0.1], seed=0)
    a, b = 0.2, 0.5
    cloud.emit(0.0, uniform(a), 100)
    cloud.advance(0.0, 0.08, uniform(a + b * 0.08), velocity_old=uniform(a))
    t, _ = residence_times(cloud.results(), 0.02)
    expected = (-a + np.sqrt(a * a + 2 * b * 0.02)) / b  # a t + b t^2 / 2 = 0.02
    np.testing.assert_allclose(t, expected, rtol=1e-5)


def test_shear_flow_distribution():
    # u_x(y) = U (1 + alpha cos(2 pi y / Ly)); tracers enter with density ~ u(y), so
    # P(t_res <= t) = [acos(c) + alpha sqrt(1 - c^2)] / pi, c = (H / (U t) - 1) / alpha
    U, alpha, H = 0.25, 0.5, 0.05
    # the interpolated profile flattens the peak by alpha (pi / ny)^2 / 2 and near the fastest
    # time the CDF grows like a square root: 256 cells keep that below the KS tolerance
    grid = Grid(lo=[0, 0, 0], length=[0.1, 0.04, 0.01], cells=[32, 256, 1])
    y = grid.centres(1)
    vel = np.zeros(grid.cells + (3,))
    vel[..., 0] = (U * (1 + alpha * np.cos(2 * np.pi * y / grid.length[1])))[None, :, None]
    cloud = TracerCloud(grid, levels=[H, grid.length[0]], seed=3)
    run(cloud, vel, t_end=1.2, calls=60, per_call=200)

    def cdf(s):
        c = np.clip((H / (U * np.asarray(s)) - 1) / alpha, -1, 1)
        return (np.arccos(c) + alpha * np.sqrt(1 - c * c)) / np.pi

    # only tracers emitted early enough to have all arrived are unbiased
    last = 1.2 - H / (U * (1 - alpha)) - 0.02
    t_early, _ = residence_times(cloud.results(), H, emitted_before=last)
    assert len(t_early) == (cloud.emission_time < last).sum()
    ks = stats.kstest(t_early, cdf)
    assert ks.statistic < 0.02, ks
    assert t_early.min() >= H / (U * (1 + alpha)) * 0.99
    assert t_early.max() <= H / (U * (1 - alpha)) * 1.02


def test_pdf_and_conditional_mean():
    rng = np.random.default_rng(0)
    t = rng.uniform(0.5, 1.5, 20000)
    centres, pdf = residence_time_pdf(t, 1.0, bins=10, value_range=(0.5, 1.5))
    np.testing.assert_allclose(pdf, 1.0, atol=0.1)
    eps_ratio = 2.0 - t  # residence time linear in the encountered eps
    c, mean, count = conditional_mean(eps_ratio, t, bins=5, value_range=(0.5, 1.5))
    np.testing.assert_allclose(mean, 2.0 - c, atol=0.01)
    assert count.sum() == 20000
