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


def test_wen_yu_and_gidaspow_agree_above_eps_08():
    assert _core.drag_coefficient("gidaspow", 0.85, 20.0) == _core.drag_coefficient("wen_yu", 0.85, 20.0)
    # Ergun below: 150 phi / (18 eps^2) + 1.75 Re / (18 eps)
    eps, re = 0.5, 4.0
    assert _core.drag_coefficient("gidaspow", eps, re) == pytest.approx(150 * 0.5 / (18 * 0.25) + 1.75 * re / (18 * 0.5))
