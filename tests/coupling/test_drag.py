"""Drag laws (Eqs. 11-13) against their closed forms and limits."""

import math

import pytest

from fluidbed import _core


@pytest.mark.parametrize("law", ["beetstra", "wen_yu", "gidaspow"])
def test_isolated_sphere_in_stokes_flow_has_unit_coefficient(law):
    assert math.isfinite(_core.drag_coefficient(law, 1.0 + 1e-15, 10.0))  # eps a rounding above 1
    assert _core.drag_coefficient(law, 1.0, 0.0) == pytest.approx(1.0, abs=1e-12)
    assert _core.drag_coefficient(law, 1.0, 1e-10) == pytest.approx(1.0, abs=1e-6)


def test_beetstra_closed_form():
    eps, re = 0.6, 10.0
    phi = 1 - eps
    expected = (10 * phi / eps**2 + eps**2 * (1 + 1.5 * math.sqrt(phi))
                + 0.413 * re / (24 * eps**2) * (1 / eps + 3 * eps * phi + 8.4 * re**-0.343)
                / (1 + 10 ** (3 * phi) * re ** (-0.5 - 2 * phi)))
    assert _core.drag_coefficient("beetstra", eps, re) == pytest.approx(expected, rel=1e-14)
    # continuous as Re -> 0 (the inertial term vanishes like Re^0.657)
    assert _core.drag_coefficient("beetstra", eps, 1e-8) == pytest.approx(_core.drag_coefficient("beetstra", eps, 0.0), rel=1e-4)


def test_beta_is_stokes_drag_for_an_isolated_particle():
    mu, d = 1.77e-5, 2.1e-4
    assert _core.drag_beta("beetstra", "interstitial", 1.13, mu, d, 1.0, 1e-9) == pytest.approx(3 * math.pi * mu * d, rel=1e-6)


def test_superficial_reynolds_uses_eps_times_slip():
    args = ("beetstra", 1.13, 1.77e-5, 2.1e-4, 0.5)
    sup = _core.drag_beta(args[0], "superficial", *args[1:], 0.4)
    inter = _core.drag_beta(args[0], "interstitial", *args[1:], 0.2)  # same Re: 0.5 * 0.4 = 0.2
    assert sup == pytest.approx(inter, rel=1e-14)


RHO, MU, D = 1.13, 1.77e-5, 2.1e-4  # the paper's gas and particles (Table 1)


def per_particle(beta_per_volume, eps):
    """Two-fluid drag coefficients are per unit volume of mixture: one particle's share is
    V_p / (1 - eps) of it."""
    return beta_per_volume * math.pi / 6 * D**3 / (1 - eps)


def wen_yu_beta(eps, slip):
    """Wen & Yu (1966) in its two-fluid form: beta = 3/4 C_d eps (1 - eps) rho |w| / d
    eps^-2.65, C_d = 24 / Re_s (1 + 0.15 Re_s^0.687) below Re_s = 1000 and 0.44 above,
    Re_s = eps rho d |w| / mu, w the interstitial slip."""
    re_s = eps * RHO * D * slip / MU
    cd = 24 / re_s * (1 + 0.15 * re_s**0.687) if re_s < 1000 else 0.44
    return per_particle(0.75 * cd * eps * (1 - eps) * RHO * slip / D * eps**-2.65, eps)


def ergun_beta(eps, slip):
    """Ergun's law as Gidaspow (1994) writes it for dense beds:
    beta = 150 (1 - eps)^2 mu / (eps d^2) + 1.75 (1 - eps) rho |w| / d."""
    return per_particle(150 * (1 - eps) ** 2 * MU / (eps * D**2) + 1.75 * (1 - eps) * RHO * slip / D, eps)


# slips giving Re_s from 0.01 to beyond 1000, where C_d is the constant 0.44
CASES = [(eps, slip) for eps in (0.45, 0.6, 0.79, 0.81, 0.95) for slip in (1e-3, 0.3, 5.0, 150.0)]


@pytest.mark.parametrize("eps,slip", CASES)
def test_wen_yu_matches_its_closed_form(eps, slip):
    assert _core.drag_beta("wen_yu", "interstitial", RHO, MU, D, eps, slip) == pytest.approx(wen_yu_beta(eps, slip), rel=1e-12)


@pytest.mark.parametrize("eps,slip", CASES)
def test_gidaspow_is_ergun_below_eps_08_and_wen_yu_above(eps, slip):
    expected = ergun_beta(eps, slip) if eps < 0.8 else wen_yu_beta(eps, slip)
    assert _core.drag_beta("gidaspow", "interstitial", RHO, MU, D, eps, slip) == pytest.approx(expected, rel=1e-12)
