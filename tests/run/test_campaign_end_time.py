"""The campaign's end time (validation/end_time.py): the start-up second, then the paper's
flow-through times L_x / U_in (25 in 2-D, 8 in 3-D), with U_in from Eq. 22 computed here."""

import math
from pathlib import Path

from fluidbed.case import Case

ROOT = Path(__file__).resolve().parents[2]


def _minimum_fluidization_velocity():  # Eq. 22 with Table 1 and eps_mf = 1 - pi / 6
    d, rho_p, rho_f, mu, g = 2.1e-4, 3300.0, 1.13, 1.77e-5, 9.81
    eps = 1.0 - math.pi / 6.0
    return d**2 * (rho_p - rho_f) * g / (150.0 * mu) * eps**3 / (1.0 - eps)


def test_a_2d_run_goes_on_for_25_flow_throughs_after_its_first_second(validation_script):
    case = Case.load(str(ROOT / "validation" / "cases" / "R3-4H0-ramp.toml"))
    expected = 1.0 + 25.0 * 0.3 / (5.0 * _minimum_fluidization_velocity())
    assert math.isclose(validation_script("end_time").end_time(case), expected, rel_tol=1e-6)


def test_the_3d_run_goes_on_for_8(validation_script):
    case = Case.load("3D")
    expected = 1.0 + 8.0 * case.domain.length[0] / (5.0 * _minimum_fluidization_velocity())
    assert math.isclose(validation_script("end_time").end_time(case), expected, rel_tol=1e-6)
