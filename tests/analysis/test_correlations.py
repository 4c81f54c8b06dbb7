"""Correlations against values computed by hand for Table 1 (rho_f 1.13, mu 1.77e-5,
rho_p 3300, d_p 2.1e-4, g 9.81)."""

import math

import pytest

from fluidbed.analysis import correlations as c

TABLE1 = dict(diameter=2.1e-4, particle_density=3300.0, gas_density=1.13, gas_viscosity=1.77e-5,
              gravity=9.81)


def test_minimum_fluidization_velocity_table1():
    # eps = 1 - pi/6 = 0.4764; eps^3/(1-eps) = 0.20650; d^2 drho g/(150 mu) = 0.53754 m/s
    assert c.minimum_fluidization_velocity(**TABLE1) == pytest.approx(0.11100, rel=2e-4)


def test_rise_velocity_eq33():
    # 0.71 sqrt(9.81 * 0.01) = 0.71 * 0.313209 = 0.222378
    assert c.bubble_rise_velocity(0.01) == pytest.approx(0.222378, rel=1e-5)


def test_catchment_area_is_one_cell_and_four_root_is_a_length():
    dx = 0.15 / 384
    for dim, spacing in ((3, (dx, dx, dx)), (2, (dx, dx, 2.297e-4))):
        a0 = c.cell_catchment_area(spacing, dim)
        assert 4 * math.sqrt(a0) == pytest.approx(1.5625e-3)


def test_darton_eq34_hand_value():
    u_mf = c.minimum_fluidization_velocity(**TABLE1)
    u_in = 5 * u_mf  # 0.55500 m/s; excess 0.44400 m/s, ^0.4 = 0.722692
    a0 = (0.15 / 384) ** 2  # 4 sqrt(A0) = 1.5625e-3 m
    # h = 0.05 m: (0.0515625)^0.8 = 0.0932969; g^-0.2 = 0.633383
    # D_b = 0.54 * 0.722692 * 0.0932969 * 0.633383 = 0.0230611 m
    assert c.darton_bubble_diameter(0.05, u_in, u_mf, a0) == pytest.approx(0.0230611, rel=1e-4)
    assert c.darton_bubble_diameter(0.05, u_mf, u_mf, a0) == 0.0


def test_bulk_time_and_equivalent_diameters():
    assert c.bulk_residence_time(0.09, 0.555) == pytest.approx(0.162162, rel=1e-5)
    assert c.equivalent_diameter(math.pi * 0.01**2, 2) == pytest.approx(0.02)
    assert c.equivalent_diameter(math.pi / 6 * 0.02**3, 3) == pytest.approx(0.02)
