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
