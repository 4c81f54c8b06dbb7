"""The default mollification kernel (`kernel="tensor"`, coupling/tensor_kernel.hpp): Eq. 17's spline
along each direction at width delta_t = delta sqrt(23/25). Its weights against an independent
integration of Eq. 17, its second moment against the paper's radial kernel, exact normalisation,
conservation, folding at walls and periodic seams, the scatter against the weights, determinism."""
import itertools
import math

import numpy as np
import pytest
from scipy.integrate import quad

from fluidbed import Case, _core
from fluidbed.simulation.initial import lattice_particles

DX = 2.0**-10      # grid spacing [m]
LAYER = 2.297e-4   # 2-D layer thickness, smaller than DX
WIDTH_RATIO = math.sqrt(23.0 / 25.0)  # delta_t / delta: the radial kernel's second moment


def zeta(s):
    """Eq. 17, as the paper writes it."""
    s = abs(s)
    if s <= 0.5:
        return 0.25 * s**4 - 0.625 * s**2 + 115.0 / 192.0
    if s <= 1.5:
        return -s**4 / 6.0 + 5.0 / 6.0 * s**3 - 1.25 * s**2 + 5.0 / 24.0 * s + 55.0 / 96.0
    if s <= 2.5:
        return (2.5 - s) ** 4 / 24.0
    return 0.0


def line_weights(x, cells, h, periodic, delta_t):
    """Share of each cell along one direction: adaptive quadrature of zeta over the cell (split
    at the knots), images folded by hand (periodic image, or mirror cell at a wall)."""
    if cells == 1:
        return {0: 1.0}
    centre = int(math.floor(x / h))
    out = {}
    for a in range(centre - 4, centre + 5):
        lo, hi = (a * h - x) / delta_t, ((a + 1) * h - x) / delta_t
        knots = [k for k in (-2.5, -1.5, -0.5, 0.5, 1.5, 2.5) if lo < k < hi]
        value = quad(zeta, lo, hi, points=knots or None, epsabs=1e-15, epsrel=1e-13)[0] if hi > -2.5 and lo < 2.5 else 0.0
        m = a
        if periodic:
            m %= cells
        else:
            while m < 0 or m >= cells:
                m = -1 - m if m < 0 else 2 * cells - 1 - m
        out[m] = out.get(m, 0.0) + value
    return out


def independent_weights(point, cells, lengths, periodic, delta):
    lines = [line_weights(point[d], cells[d], lengths[d] / cells[d], periodic[d], delta * WIDTH_RATIO)
             for d in range(3)]
    return {(i, j, k): wi * wj * wk for (i, wi), (j, wj), (k, wk) in
            itertools.product(lines[0].items(), lines[1].items(), lines[2].items())}


def dense(m, point):
    idx, gamma = m.weights(np.asarray(point, dtype=float))
    return {tuple(int(v) for v in i): g for i, g in zip(idx, gamma)}


def max_difference(a, b):
    return max(abs(a.get(k, 0.0) - b.get(k, 0.0)) for k in set(a) | set(b))


GRIDS = {
    # name: cells, lengths, periodic, kernel width (the default window path, and the general one)
    "3d": ((12, 12, 12), (12 * DX,) * 3, (False, True, True), DX),
    "2d": ((16, 16, 1), (16 * DX, 16 * DX, LAYER), (False, True, True), DX),
    "3d-wide-kernel": ((12, 10, 14), (12 * DX, 10 * DX, 14 * DX), (False, True, True), 1.3 * DX),
    "narrow-periodic": ((8, 8, 3), (8 * DX, 8 * DX, 3 * DX), (False, True, True), DX),
}


def mollifier(name):
    cells, lengths, periodic, delta = GRIDS[name]
    return _core.Mollifier(cells, (0.0, 0.0, 0.0), lengths, periodic, delta)


def sample_points(name, count=12):
    cells, lengths, _, _ = GRIDS[name]
    rng = np.random.default_rng(7)
    h = np.array(lengths) / np.array(cells)
    points = [rng.random(3) * np.array(lengths) for _ in range(count)]
    points += [(np.array(cells) // 2 + np.array(frac)) * h for frac in ((0.5, 0.5, 0.5), (0, 0, 0), (0, 0.5, 1))]
    points += [np.array([x, 0.3 * lengths[1], 0.8 * lengths[2]]) for x in (0.0, 0.2 * h[0], lengths[0] - 0.4 * h[0], lengths[0])]
    return points


@pytest.mark.parametrize("name", list(GRIDS))
def test_weights_match_an_independent_integration_of_eq17(name):
    m = mollifier(name)
    assert m.kernel == "tensor"
    cells, lengths, periodic, delta = GRIDS[name]
    worst = 0.0
    for point in sample_points(name):
        got = dense(m, point)
        assert abs(sum(got.values()) - 1.0) <= 1e-14
        worst = max(worst, max_difference(got, independent_weights(point, cells, lengths, periodic, delta)))
    print(f"{name}: max |gamma - independent| {worst:.1e}")
    assert worst <= 1e-13


@pytest.mark.parametrize("name", ["3d", "2d"])
def test_second_moment_matches_the_radial_kernel(name):
    """The filter width: sum_i gamma_i (x_i - x_p)^2 along each direction equals the radial
    kernel's at any position (both 23/60 delta^2 + h^2/12 to within their discretisation), where
    the spline at width delta itself would give 25/60 delta^2 + h^2/12, 7 % more."""
    cells, lengths, periodic, delta = GRIDS[name]
    tensor = mollifier(name)
    radial = _core.Mollifier(cells, (0.0, 0.0, 0.0), lengths, periodic, delta, kernel="radial")
    h = np.array(lengths) / np.array(cells)
    rng = np.random.default_rng(3)
    for _ in range(6):
        point = (np.array(cells) // 2 + rng.random(3)) * h
        moments = []
        for m in (tensor, radial):
            idx, gamma = m.weights(point)
            offset = (idx + 0.5) * h - point
            moments.append([float(gamma @ offset[:, d] ** 2) / delta**2 for d in range(2)])
        for d in range(2):
            assert abs(moments[0][d] - moments[1][d]) <= 3e-4, (moments, point)
            assert abs(moments[0][d] - (23.0 / 60.0 + 1.0 / 12.0)) <= 3e-4


@pytest.mark.parametrize("name", list(GRIDS))
def test_scatter_deposits_each_particle_by_its_weights(name):
    """The scatter's own path (the fixed window of 8 cells, or the general lines) against the
    weights of each particle, one particle at a time and all together."""
    m = mollifier(name)
    cells, lengths, _, _ = GRIDS[name]
    points = sample_points(name, count=40)
    expected = np.zeros(cells)
    for point in points:
        one = np.zeros(cells)
        for key, g in dense(m, point).items():
            one[key] += g / m.cell_volume
        assert np.max(np.abs(m.scatter(point[None, :], np.ones(1)) - one)) <= 1e-14 / m.cell_volume
        expected += 0.7 * one
    together = m.scatter(np.array(points), np.full(len(points), 0.7))
    assert np.max(np.abs(together - expected)) <= 1e-13 / m.cell_volume


def test_walls_fold_into_mirror_cells_and_a_single_cell_takes_every_image():
    walled = _core.Mollifier((12, 8, 8), (0.0, 0.0, 0.0), (12 * DX, 8 * DX, 8 * DX), (False, True, True), DX)
    open_grid = _core.Mollifier((24, 8, 8), (-6 * DX, 0.0, 0.0), (24 * DX, 8 * DX, 8 * DX), (True, True, True), DX)
    for x in (0.0, 0.2 * DX, 1.7 * DX, 12 * DX - 0.4 * DX, 12 * DX):
        point = np.array([x, 3.3 * DX, 4.6 * DX])
        expected = {}
        for (i, j, k), v in dense(open_grid, point).items():
            m = i - 6
            m = -1 - m if m < 0 else (23 - m if m >= 12 else m)
            expected[(m, j, k)] = expected.get((m, j, k), 0.0) + v
        assert max_difference(dense(walled, point), expected) <= 1e-15
    thin = _core.Mollifier((10, 10, 1), (0.0, 0.0, 0.0), (10 * DX, 10 * DX, LAYER), (False, True, True), DX)
    layered = _core.Mollifier((10, 10, 24), (0.0, 0.0, 0.0), (10 * DX, 10 * DX, 24 * LAYER), (False, True, True), DX)
    point = np.array([4.3 * DX, 5.8 * DX, 0.7 * LAYER])
    summed = {}
    for (i, j, _), v in dense(layered, point).items():
        summed[(i, j, 0)] = summed.get((i, j, 0), 0.0) + v
    assert max_difference(dense(thin, point), summed) <= 1e-15


def test_r3_bed_conserves_its_volume_at_0_4():
    case = Case.load("R3")
    particles = lattice_particles(case)
    m = _core.Mollifier(tuple(case.cells), (0.0, 0.0, 0.0), tuple(case.box_length), tuple(case.periodic),
                        case.box_length[0] / case.cells[0])
    volume = np.pi / 6.0 * particles["diameter"] ** 3
    solid = m.scatter(particles["position"], volume)
    assert abs(solid.sum() * m.cell_volume - volume.sum()) <= 1e-12 * volume.sum()
    bed = solid[20:150, 10:-10, 0]
    assert abs(bed.mean() - 0.4) < 2e-3 and bed.max() - bed.min() < 0.02, (bed.mean(), np.ptp(bed))


@pytest.mark.parametrize("name", ["3d", "2d", "3d-wide-kernel"])
def test_conservation_and_thread_count_independence(name):
    cells, lengths, _, _ = GRIDS[name]
    big = tuple(c if c == 1 else 3 * c for c in cells)
    size = tuple(l if c == 1 else 3 * l for c, l in zip(cells, lengths))
    m = _core.Mollifier(big, (0.0, 0.0, 0.0), size, (False, True, True), GRIDS[name][3])
    rng = np.random.default_rng(11)
    n = 20000
    position = rng.random((n, 3)) * np.array(size)
    position[: n // 2, 0] *= 0.4
    position[:50, 0] = 0.0
    quantity = rng.normal(size=(n, 5))
    previous = _core.max_threads()
    try:
        results = []
        for threads in (1, 2):
            _core.set_threads(threads)
            results.append(m.scatter5(position, quantity))
    finally:
        _core.set_threads(previous)
    assert np.array_equal(results[0], results[1])
    for comp in range(5):
        total = results[0][..., comp].sum() * m.cell_volume
        assert abs(total - quantity[:, comp].sum()) <= 1e-12 * np.abs(quantity[:, comp]).sum()
    assert np.array_equal(m.scatter5(position, np.stack([quantity[:, 2]] * 5, 1))[..., 3],
                          m.scatter(position, quantity[:, 2]))


def test_unknown_kernel_is_refused():
    with pytest.raises(ValueError, match="'tensor' or 'radial'"):
        _core.Mollifier((4, 4, 4), (0, 0, 0), (1, 1, 1), (False, True, True), 0.25, kernel="gaussian")
