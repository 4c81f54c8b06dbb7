"""Batch means against processes whose standard error of the mean is known analytically."""

import numpy as np

from fluidbed.analysis.batch_means import batch_mean, batch_mean_in_time


def ar1(n, phi, rng):
    """x_k = phi x_{k-1} + noise: correlated samples of unit variance."""
    x = np.empty(n)
    x[0] = rng.standard_normal()
    noise = rng.standard_normal(n) * np.sqrt(1 - phi**2)
    for k in range(1, n):
        x[k] = phi * x[k - 1] + noise[k]
    return x


def test_the_error_of_correlated_samples_is_the_analytic_one():
    """For an AR(1) process the variance of the mean of n samples is (1 + phi)/(1 - phi) / n:
    19 times the naive 1/n at phi = 0.9. Over 200 realisations the batch-means error matches
    it within 15 %, where the naive error would be 4.4 times too small."""
    rng = np.random.default_rng(5)
    n, phi = 20_000, 0.9
    exact = np.sqrt((1 + phi) / (1 - phi) / n)
    errors = [batch_mean(ar1(n, phi, rng))["error"] for _ in range(200)]
    assert abs(np.sqrt(np.mean(np.square(errors))) / exact - 1) < 0.15
    naive = 1 / np.sqrt(n)
    assert exact / naive > 4


def test_independent_batches_have_a_small_lag_one_correlation():
    rng = np.random.default_rng(6)
    lags = [batch_mean(ar1(20_000, 0.9, rng))["lag1"] for _ in range(100)]
    assert abs(np.mean(lags)) < 0.2  # batches of 2,000 samples, 100 correlation times each
    short = [batch_mean(ar1(200, 0.99, rng))["lag1"] for _ in range(100)]
    assert np.mean(short) > 0.3  # batches of 20 samples within one correlation time


def test_too_few_samples_give_no_error_bar():
    r = batch_mean(np.arange(15.0))
    assert r["mean"] == 7.0 and np.isnan(r["error"]) and r["batches"] == 0


def test_events_in_time_windows():
    """Values at event times: the windows' means give the error; empty windows are skipped."""
    rng = np.random.default_rng(7)
    times = np.sort(rng.uniform(0, 10, 5000))
    values = 2.0 + rng.standard_normal(5000)
    r = batch_mean_in_time(times, values, 0.0, 10.0)
    assert abs(r["mean"] - 2.0) < 0.05 and r["batches"] == 10
    assert 0.5 < r["error"] / (1 / np.sqrt(5000)) < 2.0  # independent values: about the naive error
    gap = (times < 3) | (times > 5)
    assert batch_mean_in_time(times[gap], values[gap], 0.0, 10.0)["batches"] == 8


def test_profile_errors_from_blocks_of_samples():
    """A layer whose eps_f is an AR(1) process about 0.5 (phi = 0.9, sd 0.05): the profile's
    batch-means error is the analytic error of the mean, within the scatter of one estimate."""
    from fluidbed.analysis.grid import Grid
    from fluidbed.analysis.statistics import GasProfileAccumulator

    grid = Grid(lo=(0, 0, 0), length=(0.02, 0.01, 0.001), cells=(2, 1, 1))
    acc = GasProfileAccumulator(grid, block_samples=20)
    rng = np.random.default_rng(8)
    n, phi, sd = 8000, 0.9, 0.05
    series = 0.5 + sd * ar1(n, phi, rng)
    for k, value in enumerate(series):
        acc.add(float(k), np.full((2, 1, 1), value), np.zeros((2, 1, 1, 3)))
    p = acc.profiles()
    exact = sd * np.sqrt((1 + phi) / (1 - phi) / n)
    assert p["block_volume_fraction"].shape == (400, 2)
    np.testing.assert_allclose(p["volume_fraction_mean_error"], exact, rtol=0.6)
    assert np.all(p["volume_fraction_mean_error"] > 2 * sd / np.sqrt(n))  # more than the naive error
