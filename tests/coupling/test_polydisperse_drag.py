"""Polydisperse drag (cpp/coupling/drag.hpp): Beetstra's law for a particle in a mixture, against
its closed form and limits, and the coupled step's local Sauter mean diameter."""

import math

import numpy as np
import pytest

from fluidbed import _core
from fluidbed.case import Case
from fluidbed.simulation import Simulation

RHO, MU = 1.13, 1.77e-5


def beetstra(eps, re):
    """F(eps, Re) of Beetstra et al. (2007), Eq. 12 of the paper, written out here."""
    phi = 1.0 - eps
    viscous = 10 * phi / eps**2 + eps**2 * (1 + 1.5 * math.sqrt(phi))
    if re < 1e-12:  # the inertial term vanishes like Re^0.657
        return viscous
    inertial = 0.413 * re / (24 * eps**2) * (1 / eps + 3 * eps * phi + 8.4 * re**-0.343) / (
        1 + 10 ** (3 * phi) * re ** (-0.5 - 2 * phi))
    return viscous + inertial


def mixture_beta(d_i, d_mean, eps, slip):
    """beta_i = 3 pi mu d_i eps F(eps, Re_<d>) (eps + phi y + 0.064 eps y^2) / (1 + 0.064 eps)."""
    y, phi = d_i / d_mean, 1.0 - eps
    re = RHO * d_mean * slip / MU
    return 3 * math.pi * MU * d_i * eps * beetstra(eps, re) * (eps + phi * y + 0.064 * eps * y * y) / (1 + 0.064 * eps)


def beta(d_i, eps, slip, d_mean=0.0, law="beetstra"):
    return _core.drag_beta(law, "interstitial", RHO, MU, d_i, eps, slip, d_mean)


@pytest.mark.parametrize("eps", [0.4, 0.6, 0.9])
def test_bidisperse_mixture_closed_form(eps):
    d_small, d_large = 1.5e-4, 3e-4
    n_small, n_large = 3.0, 1.0  # number ratio of the mixture
    d32 = (n_small * d_small**3 + n_large * d_large**3) / (n_small * d_small**2 + n_large * d_large**2)
    for d in (d_small, d_large):
        assert beta(d, eps, 0.4, d32) == pytest.approx(mixture_beta(d, d32, eps, 0.4), rel=1e-12)
    # per unit of its own Stokes drag, the larger particle of a dense mixture is held harder
    ratio_large = beta(d_large, eps, 0.4, d32) / d_large
    ratio_small = beta(d_small, eps, 0.4, d32) / d_small
    assert ratio_large > ratio_small


def test_one_size_is_the_monodisperse_law():
    for eps in (0.35, 0.5, 0.8, 1.0):
        for slip in (0.0, 0.05, 1.0):
            assert beta(2e-4, eps, slip, 2e-4) == pytest.approx(beta(2e-4, eps, slip), rel=1e-14)


def test_isolated_spheres_feel_stokes_drag():
    """eps -> 1 at Re -> 0: each sphere's own 3 pi mu d, whatever its neighbours' mean size,
    within the fit's (1 + 0.064 y^2) / 1.064."""
    for y in (0.5, 1.0, 2.0):
        stokes = 3 * math.pi * MU * 2e-4
        assert beta(2e-4, 1.0, 1e-9, 2e-4 / y) / stokes == pytest.approx((1 + 0.064 * y * y) / 1.064, rel=1e-6)


def test_other_laws_keep_the_own_diameter():
    for law in ("wen_yu", "gidaspow"):
        assert beta(1.5e-4, 0.6, 0.3, 2.5e-4, law) == beta(1.5e-4, 0.6, 0.3, 0.0, law)


def bidisperse_bed(tmp_path, *extra):
    case = Case.load("demo-2d").with_overrides([
        "particles.size_distribution.kind='discrete'", "particles.size_distribution.diameters=[1.5e-4, 3e-4]",
        "particles.size_distribution.fractions=[0.75, 0.25]", "particles.initial.solid_fraction=0.1",
        "particles.initial.height=0.006", "domain.length=[0.015, 0.006]", "domain.cells=[36, 14]",
        "analysis.enabled=false", f"output.directory='{tmp_path}'", *extra])
    return Simulation(case)


def test_coupled_step_samples_the_local_sauter_mean(tmp_path):
    sim = bidisperse_bed(tmp_path)
    assert sim.coupling.polydisperse
    sim.run(steps=1, progress=False)
    dem = sim._core
    d = 2 * np.asarray(dem.radius)
    x = np.asarray(dem.position)
    mean = np.asarray(dem.mean_diameter)
    assert len(mean) == len(d)
    # the lattice mixes the sizes at random: in the bulk the local Sauter mean is the bed's
    d32 = np.sum(d**3) / np.sum(d**2)
    bulk = (x[:, 0] > 0.0015) & (x[:, 0] < 0.0045)
    assert np.median(mean[bulk]) == pytest.approx(d32, rel=0.03)
    assert np.all((mean > 1.5e-4 * 0.999) & (mean < 3e-4 * 1.001))
    # every particle's drag coefficient is the mixture law at what it sampled: the step began
    # from rest (drag evaluated once per gas step, at the start)
    u_f = np.asarray(dem.fluid_velocity)
    eps = np.asarray(dem.fluid_volume_fraction)
    expected = [mixture_beta(d[i], mean[i], eps[i], np.linalg.norm(u_f[i])) for i in range(len(d))]
    assert np.asarray(dem.drag_coefficient) == pytest.approx(np.array(expected), rel=1e-10)
