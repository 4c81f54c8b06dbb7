"""Particle -> gas mollification with the paper's radial kernel (Eqs. 17-19, `kernel="radial"`):
exact normalisation, conservation, folding at periodic and wall boundaries, tabulation error
against direct quadrature, the weights against an independent integration of Eq. 17,
determinism. The default tensor kernel: test_mollifier_tensor.py."""
import functools
import itertools

import numpy as np
import pytest
from scipy.integrate import cubature

from fluidbed import Case, _core
from fluidbed.simulation.initial import lattice_particles

Mollifier = functools.partial(_core.Mollifier, kernel="radial")

DX = 2.0**-10        # grid spacing [m] (~1 mm), a power of 2: cell centres and faces are exact
LAYER = 2.297e-4     # 2-D layer thickness (one lattice spacing) [m], smaller than DX
# Tolerances on max |gamma_table - gamma_reference| (docs/coupling.md, "Mollification").
TABLE_TOLERANCE_3D = 2e-4    # 16 intervals per half cell (measured ~9e-5)
TABLE_TOLERANCE_2D = 2e-5    # 64 intervals per half cell (measured ~7e-6)
QUADRATURE_TOLERANCE = 2e-6  # default quadrature against a high-order one (measured ~1e-6)
REFERENCE = dict(direct=True, outer_points=12, outer_subintervals=6, inner_points=12)


def grid_3d(cells=12, **kw):
    return Mollifier((cells, cells, cells), (0.0, 0.0, 0.0), (cells * DX,) * 3,
                           (False, True, True), DX, **kw)


def grid_2d(cells=16, **kw):
    return Mollifier((cells, cells, 1), (0.0, 0.0, 0.0), (cells * DX, cells * DX, LAYER),
                           (False, True, True), DX, **kw)


@pytest.fixture(scope="module")
def mollifier_3d():
    return grid_3d()


@pytest.fixture(scope="module")
def mollifier_2d():
    return grid_2d()


def dense(m, point, **kw):
    idx, gamma = m.weights(np.asarray(point, dtype=float), **kw)
    return {tuple(int(v) for v in i): g for i, g in zip(idx, gamma)}


def max_difference(a, b):
    return max(abs(a.get(k, 0.0) - b.get(k, 0.0)) for k in set(a) | set(b))


def special_points(cells, lengths):
    """Cell centres, faces, edges, corners, near periodic edges and near (and on) the walls."""
    h = np.array(lengths) / np.array(cells)
    out = []
    for frac in itertools.product((0.0, 0.5, 1.0), repeat=3):    # centres, faces, edges, corners
        out.append((np.array(cells) // 2 + np.array(frac)) * h)
    for x in (0.0, 1e-9, 0.3 * h[0], lengths[0] - 0.2 * h[0], lengths[0]):   # at the walls
        for y in (0.0, 1e-12, 0.5 * h[1], lengths[1] - 1e-12):              # periodic edges
            out.append(np.array([x, y, 0.999999 * lengths[2]]))
    return out


@pytest.mark.parametrize("which", ["3d", "2d"])
def test_weights_sum_to_one_everywhere(which, mollifier_3d, mollifier_2d):
    m = mollifier_3d if which == "3d" else mollifier_2d
    cells, lengths = ((12, 12, 12), (12 * DX,) * 3) if which == "3d" else \
        ((16, 16, 1), (16 * DX, 16 * DX, LAYER))
    worst = 0.0
    for point in special_points(cells, lengths):
        for direct in (False, True):
            idx, gamma = m.weights(point, direct=direct)
            assert np.all(idx >= 0) and np.all(idx < np.array(cells))   # nothing leaves the box
            assert np.all(gamma >= 0.0)
            worst = max(worst, abs(gamma.sum() - 1.0))
    print(f"{which}: max |sum gamma - 1| = {worst:.2e}")
    assert worst <= 1e-12


# Eq. 17 piece by piece as polynomials in s: {power: coefficient}, on (lower knot, upper knot]
ZETA_PIECES = ((0.0, 0.5, {0: 115 / 192, 2: -5 / 8, 4: 1 / 4}),
               (0.5, 1.5, {0: 55 / 96, 1: 5 / 24, 2: -5 / 4, 3: 5 / 6, 4: -1 / 6}),
               (1.5, 2.5, {0: 2.5**4 / 24, 1: -4 * 2.5**3 / 24, 2: 6 * 2.5**2 / 24, 3: -4 * 2.5 / 24,
                           4: 1 / 24}))  # (2.5 - s)^4 / 24 expanded


def _power_antiderivatives(z, rho2):
    """int_0^z s^n dz' for n = 0..4, s = sqrt(rho^2 + z'^2), in closed form."""
    s = np.sqrt(rho2 + z * z)
    rho = np.sqrt(rho2)
    asinh = np.where(rho2 > 0, rho2 * np.arcsinh(z / np.where(rho2 > 0, rho, 1.0)), 0.0)
    return {0: z, 1: 0.5 * (z * s + asinh), 2: rho2 * z + z**3 / 3,
            3: z * s**3 / 4 + 3 * rho2 * z * s / 8 + 3 * rho2 * asinh / 8,
            4: rho2**2 * z + 2 * rho2 * z**3 / 3 + z**5 / 5}


def zeta_line_integral(rho2, z):
    """int_0^z zeta(sqrt(rho^2 + z'^2)) dz' (Eq. 17), exactly: on each piece zeta is a
    polynomial in s, whose powers have closed-form antiderivatives along a line."""
    sign, z = np.sign(z), np.abs(z)
    total = 0.0
    for lower, upper, poly in ZETA_PIECES:
        # the piece lies at sqrt(lower^2 - rho^2) <= |z'| <= sqrt(upper^2 - rho^2)
        a = np.minimum(np.sqrt(np.maximum(lower**2 - rho2, 0.0)), z)
        b = np.minimum(np.sqrt(np.maximum(upper**2 - rho2, 0.0)), z)
        fa, fb = _power_antiderivatives(a, rho2), _power_antiderivatives(b, rho2)
        total = total + sum(c * (fb[n] - fa[n]) for n, c in poly.items())
    return sign * total


def independent_weights(point, lo, length, cells, periodic, delta, atol=1e-10):
    """gamma of Eqs. 18-19 by direct integration of Eq. 17 over each cell: along z in closed
    form, over x and y by scipy's adaptive cubature (Gauss-Kronrod), then normalised per
    particle; periodic images are folded into the box. A single periodic cell along z (2-D)
    collects the whole line. Cells beyond a wall are not folded: use points >= 2.5 delta away."""
    p = (np.asarray(point, float) - lo) / delta
    h = np.asarray(length, float) / np.asarray(cells) / delta
    base = np.floor(p / h).astype(int)
    reach = np.arange(-3, 4)  # the support, 2.5 delta, spans at most 3 cells on each side
    lower = [(base[a] + reach) * h[a] - p[a] for a in range(3)]  # cell faces, particle at 0
    if cells[2] == 1 and periodic[2]:
        z_faces, k_index = np.array([-3.0, 3.0]), np.array([0])
    else:
        z_faces, k_index = np.append(lower[2], lower[2][-1] + h[2]), base[2] + reach

    def integrand(ut):  # ut: (m, 2) in the unit square, mapped into every (x, y) cell at once
        x = lower[0][None, :] + ut[:, :1] * h[0]
        y = lower[1][None, :] + ut[:, 1:] * h[1]
        rho2 = (x[:, :, None] ** 2 + y[:, None, :] ** 2)[..., None]
        along_z = zeta_line_integral(rho2, z_faces)
        return np.diff(along_z, axis=-1) * (h[0] * h[1])

    raw = cubature(integrand, [0.0, 0.0], [1.0, 1.0], atol=atol, rtol=0.0).estimate
    weights = {}
    for a, i in enumerate(base[0] + reach):
        for b, j in enumerate(base[1] + reach):
            for c, k in enumerate(k_index):
                if raw[a, b, c] > 0:
                    key = (int(i), int(j) % cells[1], int(k) % cells[2])
                    weights[key] = weights.get(key, 0.0) + raw[a, b, c]
    total = sum(weights.values())
    return {key: v / total for key, v in weights.items()}

# gamma against the independent integration of Eq. 17 (docs/coupling.md, "Quadrature"): the
# default Gauss quadrature within 1e-8 (3-D) and 1e-6 (2-D, where the z integral runs over the
# whole line), the table within its tested tolerance.
DIRECT_TOLERANCE = {"3d": 1e-8, "2d": 1e-6}


@pytest.mark.parametrize("which,offset", [("2d", (6.5, 6.5, 0.5)), ("2d", (5.0, 5.0, 0.5)),
                                          ("2d", (5.625, 5.897, 0.776)), ("3d", (6.0, 6.0, 6.0)),
                                          ("3d", (5.468, 5.303, 5.278))])
def test_weights_match_an_independent_integration_of_eq17(which, offset, mollifier_3d, mollifier_2d):
    """The kernel's shape: every cell weight (Eqs. 18-19) against Eq. 17 integrated over the
    cell independently of the package, at a cell centre, a cell corner and off-symmetry points;
    the share of the nearest 3 x 3 (x 3) cells and the cells reached are the documented ones."""
    if which == "3d":
        m, cells, lengths, tolerance = mollifier_3d, (12, 12, 12), np.array([12 * DX] * 3), TABLE_TOLERANCE_3D
    else:
        m, cells, lengths, tolerance = mollifier_2d, (16, 16, 1), np.array([16 * DX, 16 * DX, LAYER]), TABLE_TOLERANCE_2D
    point = np.array(offset) * lengths / np.array(cells)
    reference = independent_weights(point, np.zeros(3), lengths, cells, (False, True, True), DX)
    assert abs(sum(reference.values()) - 1.0) < 1e-14
    direct, table = max_difference(dense(m, point, direct=True), reference), max_difference(dense(m, point), reference)
    print(f"{which} {offset}: max |gamma - independent| default quadrature {direct:.1e}, table {table:.1e}")
    assert direct <= DIRECT_TOLERANCE[which]
    assert table <= tolerance
    home = np.floor(np.array(offset)).astype(int)
    active = 3 if which == "3d" else 2
    near = sum(v for k, v in reference.items() if np.max(np.abs(np.array(k) - home)[:active]) <= 1)
    if which == "3d" and offset == (6.0, 6.0, 6.0):   # a corner: 84.4 %, 160 cells reached
        assert near == pytest.approx(0.844, abs=5e-4) and len(reference) == 160
    if which == "2d" and offset == (6.5, 6.5, 0.5):   # a cell centre: 97.6 %, 25 columns
        assert near == pytest.approx(0.976, abs=5e-4) and len(reference) == 25


def test_tabulated_weights_agree_with_direct_quadrature(mollifier_3d, mollifier_2d):
    rng = np.random.default_rng(7)
    report = {}
    for name, m, lengths, tolerance in (
            ("3d", mollifier_3d, np.array([DX, DX, DX]), TABLE_TOLERANCE_3D),
            ("2d", mollifier_2d, np.array([DX, DX, LAYER]), TABLE_TOLERANCE_2D)):
        table_error = quadrature_error = 0.0
        for _ in range(12):
            point = (np.array([5.0, 5.0, 0.0]) + rng.random(3)) * lengths
            reference = dense(m, point, **REFERENCE)
            table_error = max(table_error, max_difference(dense(m, point), reference))
            quadrature_error = max(quadrature_error,
                                   max_difference(dense(m, point, direct=True), reference))
        report[name] = (table_error, quadrature_error)
        assert table_error <= tolerance, (name, table_error)
        assert quadrature_error <= QUADRATURE_TOLERANCE, (name, quadrature_error)
    print("max |gamma - reference| (table, default quadrature):", report)


def test_mirrored_and_whole_cell_tables_agree():
    """Both table layouts hold the same integrals at the same nodes: they agree to within the
    interpolation error, exactly at the nodes, and both scatter what weights() reports."""
    rng = np.random.default_rng(9)
    whole = grid_2d(cells=12, table_intervals=16, mirror=0)
    half = grid_2d(cells=12, table_intervals=16, mirror=1)
    assert not whole.table_mirrored and half.table_mirrored
    node = np.array([5 + 27 / 32, 6 + 3 / 32, 0.5]) * np.array([DX, DX, LAYER])
    assert max_difference(dense(whole, node), dense(half, node)) <= 1e-15
    for _ in range(5):
        point = (np.array([5.0, 5.0, 0.0]) + rng.random(3)) * np.array([DX, DX, LAYER])
        assert max_difference(dense(whole, point), dense(half, point)) <= 1e-4
        for m in (whole, half):
            field = m.scatter(point[None, :], np.ones(1)) * m.cell_volume
            idx, gamma = m.weights(point)
            assert np.allclose(field[tuple(idx.T)], gamma, rtol=1e-13, atol=1e-17)
            assert abs(field.sum() - 1.0) <= 1e-13


def test_quadrature_converges():
    """The direct quadrature itself: refining it changes the weights by less than 1e-8."""
    m = grid_3d(table_intervals=1)
    point = np.array([6.31, 6.17, 6.73]) * DX
    fine = dense(m, point, direct=True, outer_points=16, outer_subintervals=8, inner_points=16)
    assert max_difference(dense(m, point, **REFERENCE), fine) < 1e-8


def test_centred_particle_spreads_symmetrically(mollifier_3d, mollifier_2d):
    g = dense(mollifier_3d, np.array([6.5, 6.5, 6.5]) * DX)
    for (i, j, k), value in g.items():
        a, b, c = i - 6, j - 6, k - 6
        for mirrored in itertools.product((a, -a), (b, -b), (c, -c)):
            # mirror images: the same Gauss nodes, mirrored, so equal to round-off
            assert abs(g[(6 + mirrored[0], 6 + mirrored[1], 6 + mirrored[2])] - value) <= 1e-15
            for perm in itertools.permutations(mirrored):   # cubic cells: axes interchangeable
                # x, y and z are integrated differently (outer Gauss / inner split at the knots):
                # equal to the quadrature error
                assert abs(g[(6 + perm[0], 6 + perm[1], 6 + perm[2])] - value) <= QUADRATURE_TOLERANCE
    g2 = dense(mollifier_2d, np.array([8.5 * DX, 8.5 * DX, 0.5 * LAYER]))
    for (i, j, _), value in g2.items():
        a, b = i - 8, j - 8
        for p, q in ((a, b), (-a, b), (a, -b), (-a, -b)):
            assert abs(g2[(8 + p, 8 + q, 0)] - value) <= 1e-15
        assert abs(g2[(8 + b, 8 + a, 0)] - value) <= QUADRATURE_TOLERANCE


def test_reach_and_27_cell_fraction(mollifier_3d, mollifier_2d):
    fractions = {}
    for label, offset in (("centre", 0.5), ("face", (0.0, 0.5, 0.5)), ("corner", 0.0)):
        point = (np.array([6.0, 6.0, 6.0]) + offset) * DX
        g = dense(mollifier_3d, point)
        centre = np.floor(point / DX).astype(int)
        near = sum(v for k, v in g.items() if np.max(np.abs(np.array(k) - centre)) <= 1)
        fractions[label] = (near, len(g))
        reach = max(np.max(np.abs(np.array(k) - centre)) for k in g)
        assert reach == 3 if label != "centre" else reach == 2   # up to 2.5 dx: 3 cells off
    # uniformly placed particles: the mean share of the 27 cells around the particle's cell
    rng = np.random.default_rng(5)
    shares = []
    for _ in range(60):
        point = (np.array([6.0, 6.0, 6.0]) + rng.random(3)) * DX
        shares.append(sum(v for k, v in dense(mollifier_3d, point).items()
                          if np.max(np.abs(np.array(k) - 6)) <= 1))
    fractions["uniform mean"] = (float(np.mean(shares)), None)
    print("3-D fraction of weight in the 27 cells around the particle's cell, cells reached:",
          fractions)
    assert 0.96 < fractions["centre"][0] < 0.97 and fractions["centre"][1] == 117
    assert 0.92 < fractions["face"][0] < 0.93
    assert 0.84 < fractions["corner"][0] < 0.85 and fractions["corner"][1] == 160
    assert 0.90 < fractions["uniform mean"][0] < 0.94
    g2 = dense(mollifier_2d, np.array([8.5 * DX, 8.5 * DX, 0.5 * LAYER]))
    near2 = sum(v for (i, j, _), v in g2.items() if abs(i - 8) <= 1 and abs(j - 8) <= 1)
    print(f"2-D fraction in the nearest 9 columns: {near2:.4f}, columns reached: {len(g2)}")


def test_wall_folds_weights_into_mirror_cells():
    """Next to a wall, the weights equal those of the same particle in an unbounded grid with
    the cells beyond the wall added to their mirror cells."""
    walled = Mollifier((12, 8, 8), (0.0, 0.0, 0.0), (12 * DX, 8 * DX, 8 * DX),
                             (False, True, True), DX, table_intervals=4)
    open_grid = Mollifier((24, 8, 8), (-6 * DX, 0.0, 0.0), (24 * DX, 8 * DX, 8 * DX),
                                (True, True, True), DX, table_intervals=4)
    for x in (0.0, 0.2 * DX, 1.7 * DX, 12 * DX - 0.4 * DX, 12 * DX):
        point = np.array([x, 3.3 * DX, 4.6 * DX])
        expected = {}
        for (i, j, k), v in dense(open_grid, point).items():
            m = i - 6                                  # cell index in the walled grid
            m = -1 - m if m < 0 else (23 - m if m >= 12 else m)
            expected[(m, j, k)] = expected.get((m, j, k), 0.0) + v
        assert max_difference(dense(walled, point), expected) <= 1e-15


def test_single_periodic_cell_collects_every_image():
    """2-D: one z cell thinner than dx; its weights equal a 3-D grid's summed over z."""
    thin = Mollifier((10, 10, 1), (0.0, 0.0, 0.0), (10 * DX, 10 * DX, LAYER),
                           (False, True, True), DX, table_intervals=2)
    layered = Mollifier((10, 10, 24), (0.0, 0.0, 0.0), (10 * DX, 10 * DX, 24 * LAYER),
                              (False, True, True), DX, table_intervals=1)
    point = np.array([4.3 * DX, 5.8 * DX, 0.7 * LAYER])
    summed = {}
    fine = dict(direct=True, outer_points=8, outer_subintervals=4, inner_points=12)
    for (i, j, _), v in dense(layered, point, **fine).items():
        summed[(i, j, 0)] = summed.get((i, j, 0), 0.0) + v
    # the two evaluate the same integrals with different quadrature splits
    assert max_difference(dense(thin, point, **fine), summed) <= 1e-7


def test_narrow_periodic_direction_wraps_repeatedly():
    """A periodic direction with fewer cells than the kernel spans still sums to one and
    matches a wide periodic grid folded by hand."""
    narrow = Mollifier((8, 8, 3), (0, 0, 0), (8 * DX, 8 * DX, 3 * DX), (False, True, True),
                             DX, table_intervals=4)
    wide = Mollifier((8, 8, 12), (0, 0, 0), (8 * DX, 8 * DX, 12 * DX), (False, True, True),
                           DX, table_intervals=4)
    point = np.array([3.2 * DX, 2.9 * DX, 1.4 * DX])
    folded = {}
    for (i, j, k), v in dense(wide, point).items():
        folded[(i, j, k % 3)] = folded.get((i, j, k % 3), 0.0) + v
    got = dense(narrow, point)
    assert abs(sum(got.values()) - 1.0) <= 1e-12
    assert max_difference(got, folded) <= 1e-15


@pytest.fixture(scope="module")
def r3():
    case = Case.load("R3")
    particles = lattice_particles(case)
    m = Mollifier(tuple(case.cells), (0.0, 0.0, 0.0), tuple(case.box_length),
                        tuple(case.periodic), case.box_length[0] / case.cells[0])
    return case, particles, m


def test_solid_volume_is_conserved_and_initial_bed_is_at_0_4(r3):
    case, particles, m = r3
    position, diameter = particles["position"], particles["diameter"]
    volume = np.pi / 6.0 * diameter**3
    solid_fraction = m.scatter(position, volume)
    assert solid_fraction.shape == tuple(case.cells)
    total = solid_fraction.sum() * m.cell_volume
    error = abs(total - volume.sum()) / volume.sum()
    print(f"R3 lattice: relative error of the total solid volume {error:.1e}")
    assert error <= 1e-12
    # 2-D: the layer thickness is the lattice spacing, so inside the bed eps_s = 0.4 (away from
    # the periodic edges, where the lattice leaves a gap of almost one spacing, 0.15 m - 652 s).
    bed = solid_fraction[20:150, 10:-10, 0]
    assert abs(bed.mean() - 0.4) < 2e-3 and bed.max() - bed.min() < 0.02, (bed.mean(), np.ptp(bed))


@pytest.mark.parametrize("mirror", [0, 1])
def test_random_particles_conserve_volume_and_momentum_3d(mirror):
    rng = np.random.default_rng(3)
    m = grid_3d(cells=16, table_intervals=4, mirror=mirror)
    assert m.table_mirrored == bool(mirror)
    n = 6000
    position = rng.random((n, 3)) * 16 * DX
    position[:50, 0] = 0.0                       # on the walls
    position[50:100, 0] = 16 * DX
    volume = np.pi / 6.0 * (rng.uniform(0.5, 1.0, n) * 5e-4) ** 3
    total = m.scatter(position, volume).sum() * m.cell_volume
    assert abs(total - volume.sum()) <= 1e-12 * volume.sum()
    # A force handed to the gas with the opposite sign conserves momentum to round-off.
    force = rng.normal(size=(n, 3)) * 1e-6
    gas_force = -m.scatter3(position, force)
    assert gas_force.shape == (16, 16, 16, 3)
    for d in range(3):
        imbalance = force[:, d].sum() + gas_force[..., d].sum() * m.cell_volume
        assert abs(imbalance) <= 1e-12 * np.abs(force[:, d]).sum(), (d, imbalance)
    # scatter3 of one component equals scatter
    assert np.array_equal(m.scatter3(position, np.stack([volume] * 3, 1))[..., 1],
                          m.scatter(position, volume))


@pytest.mark.parametrize("which,mirror", [("2d", 0), ("2d", 1), ("3d", 0), ("3d", 1)])
def test_result_independent_of_thread_count(which, mirror):
    rng = np.random.default_rng(11)
    if which == "2d":
        m = grid_2d(cells=48, table_intervals=8, mirror=mirror)
        lengths = np.array([48 * DX, 48 * DX, LAYER])
    else:
        m = grid_3d(cells=24, table_intervals=2, mirror=mirror)
        lengths = np.array([24 * DX] * 3)
    n = 20000                                    # well above the serial threshold (4096)
    position = rng.random((n, 3)) * lengths
    position[: n // 2, 0] *= 0.4                 # a denser bottom, and empty tiles at the top
    position[n // 2:, 0] *= 0.6
    quantity = rng.random((n, 3))
    previous = _core.max_threads()
    try:
        results = []
        for threads in (1, 2):
            _core.set_threads(threads)
            results.append((m.scatter(position, quantity[:, 0]), m.scatter3(position, quantity)))
    finally:
        _core.set_threads(previous)
    assert np.array_equal(results[0][0], results[1][0])
    assert np.array_equal(results[0][1], results[1][1])


def test_rejects_bad_arguments():
    with pytest.raises(ValueError, match="kernel_width"):
        Mollifier((4, 4, 4), (0, 0, 0), (1, 1, 1), (False, True, True), -1.0)
    with pytest.raises(ValueError, match="kernel_width"):
        Mollifier((64, 64, 64), (0, 0, 0), (1, 1, 1), (False, True, True), 0.2)
    m = grid_2d(cells=8, table_intervals=2)
    assert m.kernel_width == DX
    default = Mollifier((8, 8, 1), (0, 0, 0), (8 * DX, 8 * DX, LAYER), (False, True, True),
                              table_intervals=2)
    assert default.kernel_width == DX                 # delta = dx by default (§3.2)
    assert default.scatter(np.zeros((0, 3)), np.zeros(0)).sum() == 0.0
    with pytest.raises(ValueError, match="quantity"):
        m.scatter(np.zeros((3, 3)), np.zeros(2))


def test_a_kernel_reaching_far_along_z_needs_the_whole_cell_table():
    """Cells 14 times finer along z: the kernel reaches 35 cells along z (71 slots, 3,479 in
    all). The whole-cell table takes it and conserves the volume; the mirrored table, whose 3-D
    scatter weighs a z line of at most 64 slots at a time, refuses it with the way out."""
    cells, length = (10, 10, 140), (0.1, 0.1, 0.1)
    whole = Mollifier(cells, (0, 0, 0), length, (False, True, True), 0.01, table_intervals=1, mirror=0)
    assert whole.slot_count == 7 * 7 * 71
    position = np.random.default_rng(3).uniform(0.0, 0.1, (50, 3))
    volume = np.full(50, 1e-6)
    assert whole.scatter(position, volume).sum() * whole.cell_volume == pytest.approx(50e-6, rel=1e-12)
    with pytest.raises(ValueError, match="along z.*mirror = 0"):
        Mollifier(cells, (0, 0, 0), length, (False, True, True), 0.01, table_intervals=1, mirror=1)
