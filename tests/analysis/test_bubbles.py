"""Bubble identification on synthetic eps_f fields with known bubbles."""

import numpy as np
import pytest

from fluidbed.analysis.bubbles import identify_bubbles, label_regions
from fluidbed.analysis.grid import Grid

from synthetic import DENSE, VOID, cell_centres, paint_ellipsoid, periodic_difference, rotation


def grid2d(n):
    return Grid(lo=[0, 0, 0], length=[0.1, 0.1, 0.1 / n], cells=[n, n, 1])


def ellipse_extent(a, b, theta):
    """Full extents along x and y of an ellipse with semi-axis a at angle theta from x."""
    ex = 2 * np.sqrt((a * np.cos(theta)) ** 2 + (b * np.sin(theta)) ** 2)
    ey = 2 * np.sqrt((a * np.sin(theta)) ** 2 + (b * np.cos(theta)) ** 2)
    return ex, ey


# (centre x, centre y, a, b, angle): two cross the periodic y edges, one is a disk
# centres off the grid's symmetry points, so that centre errors are not zero by symmetry
ELLIPSES = [(0.03013, 0.05031, 0.010, 0.010, 0.0),
            (0.06007, 0.00517, 0.012, 0.006, 0.4),     # wraps across y = 0
            (0.04521, 0.09305, 0.009, 0.005, -1.1),    # wraps across y = Ly
            (0.02033, 0.08011, 0.008, 0.004, 1.5708)]  # horizontally elongated


def field2d(n, with_freeboard=True):
    g = grid2d(n)
    eps = np.full(g.cells, DENSE)
    for cx, cy, a, b, th in ELLIPSES:
        axes = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
        paint_ellipsoid(eps, g, np.array([cx, cy, g.length[2] / 2]), (a, b), axes)
    if with_freeboard:
        eps[cell_centres(g)[..., 0] > 0.085] = VOID  # freeboard
        # a bubble erupting into the freeboard: not a bubble
        paint_ellipsoid(eps, g, np.array([0.082, 0.03, g.length[2] / 2]), (0.006, 0.006), np.eye(2))
    return g, eps


def match(found_centres, expected, grid):
    d = np.linalg.norm(periodic_difference(found_centres[:, None, :] - expected[None, :, :], grid), axis=2)
    return np.argmin(d, axis=0)


# Accuracy on cell-resolved shapes (docs/analysis.md): the region is a staircase of whole
# cells, so every error is set by the grid resolution.
COS_HALF_DEGREE = np.cos(np.radians(0.5))


def test_2d_ellipses_count_area_centre_radii_aspect():
    g, eps = field2d(400)
    b = identify_bubbles(eps, g)
    assert len(b) == len(ELLIPSES)
    expected_centre = np.array([[cx, cy, g.length[2] / 2] for cx, cy, *_ in ELLIPSES])
    order = match(b.centre, expected_centre, g)
    dx = g.spacing[0]
    for k, (cx, cy, a, bb, th) in enumerate(ELLIPSES):
        i = order[k]
        assert b.dimension == 2
        assert b.measure[i] == pytest.approx(np.pi * a * bb, rel=0.002)           # area (Eq. 25)
        assert np.abs(periodic_difference(b.centre[i] - expected_centre[k], g)).max() < 0.05 * dx  # Eq. 26
        assert b.radii[i, 0] == pytest.approx(a, rel=0.0025)  # equivalent ellipse from Eq. 27
        assert b.radii[i, 1] == pytest.approx(bb, rel=0.0025)
        assert b.radii[i, 2] == 0.0
        assert b.equivalent_diameter[i] == pytest.approx(2 * np.sqrt(a * bb), rel=0.001)
        # cells are included whole: the cell extent is within one cell of the ellipse's
        ex, ey = ellipse_extent(a, bb, th)
        assert b.extent[i, 0] == pytest.approx(ex, abs=dx)
        assert b.extent[i, 1] == pytest.approx(ey, abs=dx)
        assert b.aspect_ratio[i] == pytest.approx(ey / ex, rel=0.013)
        if a > bb:  # the major axis direction (sign-free), within half a degree
            major = b.principal_axes[i][:2, 0]
            assert abs(major @ np.array([np.cos(th), np.sin(th)])) > COS_HALF_DEGREE
        assert np.isnan(b.eccentricity_meridional[i])


def test_freeboard_region_kept_when_not_excluded():
    g, eps = field2d(200)
    kept = identify_bubbles(eps, g, keep_labels=True)
    np.testing.assert_array_equal(np.bincount(kept.labels.ravel())[1:], kept.cell_count)
    assert len(identify_bubbles(eps, g, exclude_top=False)) == len(ELLIPSES) + 1
    # a cap on the height also removes bubbles reaching above it
    assert len(identify_bubbles(eps, g, freeboard_height=0.055)) == len(ELLIPSES) - 1


def test_2d_radii_error_shrinks_with_refinement():
    """Largest relative radius error: documented 2.5 %, 0.35 %, 0.25 % on 100², 200², 400²."""
    errors = []
    for n in (100, 200, 400):
        g, eps = field2d(n, with_freeboard=False)
        b = identify_bubbles(eps, g)
        expected = np.array([[cx, cy, 0] for cx, cy, *_ in ELLIPSES])
        order = match(b.centre, expected, g)
        errors.append(max(max(abs(b.radii[order[k], 0] - a) / a, abs(b.radii[order[k], 1] - bb) / bb)
                          for k, (_, _, a, bb, _) in enumerate(ELLIPSES)))
    print("2-D largest radius error on 100², 200², 400²:", errors)
    assert errors[0] < 0.025 and errors[1] < 0.0035 and errors[2] < 0.0025


def test_periodic_join_of_labels():
    mask = np.zeros((4, 6, 1), dtype=bool)
    mask[1, 0, 0] = mask[1, 5, 0] = True  # same region across the y faces
    mask[3, 2, 0] = True
    labels, count = label_regions(mask, (False, True, True))
    assert count == 2
    assert labels[1, 0, 0] == labels[1, 5, 0] != labels[3, 2, 0]
    labels, count = label_regions(mask, (False, False, False))
    assert count == 3


def test_lateral_band_wraps_all_round():
    g = grid2d(50)
    eps = np.full(g.cells, DENSE)
    eps[20:24] = VOID  # a void band across the whole width
    b = identify_bubbles(eps, g)
    assert len(b) == 1 and b.wraps[0, 1]
    assert b.extent[0, 1] == pytest.approx(g.length[1])
    assert b.centre[0, 0] == pytest.approx(22 * g.spacing[0])


def grid3d(n):
    return Grid(lo=[0, 0, 0], length=[0.08, 0.08, 0.08], cells=[n, n, n])


def ellipsoids(seed=3):
    rng = np.random.default_rng(seed)
    specs = [(np.array([0.0203, 0.0401, 0.0405]), (0.010, 0.010, 0.010), np.eye(3)),  # sphere
             (np.array([0.0502, 0.0753, 0.0407]), (0.012, 0.008, 0.005), rotation(rng)),  # wraps y
             (np.array([0.0451, 0.0206, 0.0031]), (0.011, 0.007, 0.006), rotation(rng)),  # wraps z
             (np.array([0.0254, 0.0021, 0.0772]), (0.009, 0.006, 0.004), rotation(rng))]  # y and z
    return specs


def field3d(n):
    g = grid3d(n)
    eps = np.full(g.cells, DENSE)
    for centre, radii, axes in ellipsoids():
        paint_ellipsoid(eps, g, centre, radii, axes)
    eps[cell_centres(g)[..., 0] > 0.072] = VOID
    paint_ellipsoid(eps, g, np.array([0.068, 0.04, 0.04]), (0.007,) * 3, np.eye(3))
    return g, eps


def test_3d_ellipsoids_random_orientations():
    g, eps = field3d(80)
    b = identify_bubbles(eps, g)
    specs = ellipsoids()
    assert len(b) == len(specs)
    expected = np.array([c for c, _, _ in specs])
    order = match(b.centre, expected, g)
    dx = g.spacing[0]
    radius_tolerance = 0.06 * dx
    for k, (centre, radii, axes) in enumerate(specs):
        i = order[k]
        a, bb, c = radii
        assert b.measure[i] == pytest.approx(4 / 3 * np.pi * a * bb * c, rel=0.006)   # Eq. 25
        assert np.abs(periodic_difference(b.centre[i] - centre, g)).max() < 0.06 * dx  # Eq. 26
        np.testing.assert_allclose(b.radii[i], radii, rtol=0, atol=radius_tolerance)  # Eqs. 27-30
        assert b.equivalent_diameter[i] == pytest.approx(2 * np.cbrt(a * bb * c), rel=0.002)
        ecc_m = np.sqrt(a * a - c * c) / a  # Eqs. 31-32
        ecc_e = np.sqrt(a * a - bb * bb) / a
        # near ecc = 0 radii apart by up to 2 dr read as ecc ~ sqrt(4 dr / a): ill-conditioned
        near_round = np.sqrt(4 * radius_tolerance / a)
        assert b.eccentricity_meridional[i] == pytest.approx(ecc_m, abs=0.003 if ecc_m > 0 else near_round)
        assert b.eccentricity_equatorial[i] == pytest.approx(ecc_e, abs=0.003 if ecc_e > 0 else near_round)
        assert b.eccentricity_meridional[i] >= b.eccentricity_equatorial[i]
        if a > bb * 1.2:  # the major axis, within half a degree
            assert abs(b.principal_axes[i][:, 0] @ axes[:, 0]) > COS_HALF_DEGREE
    # corrected Eqs. 28-30 from the principal moments of the inertia tensor
    i = order[1]
    I1, I2, I3 = b.principal_moments[i]
    V = b.measure[i]
    assert b.radii[i, 0] == pytest.approx(np.sqrt(5 * (I2 + I3 - I1) / (2 * V)))


def test_3d_radii_error_shrinks_with_refinement():
    """Largest radius error in cells: documented 0.18 dx on 40³, 0.06 dx on 80³."""
    errs = []
    for n in (40, 80):
        g, eps = field3d(n)
        b = identify_bubbles(eps, g)
        specs = ellipsoids()
        order = match(b.centre, np.array([c for c, _, _ in specs]), g)
        errs.append(max(np.abs(b.radii[order[k]] - np.array(r)).max() / g.spacing[0]
                        for k, (_, r, _) in enumerate(specs)))
    print("3-D largest radius error / dx on 40³, 80³:", errs)
    assert errs[0] < 0.18 and errs[1] < 0.06
