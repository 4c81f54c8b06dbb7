"""The cell-list neighbour search against a brute-force search over all pairs."""

import numpy as np
import pytest

from fluidbed import _core


def brute_force_pairs(position, radius, length, periodic, reach):
    d = position[:, None, :] - position[None, :, :]
    for axis in range(3):
        if periodic[axis]:
            d[..., axis] -= length[axis] * np.rint(d[..., axis] / length[axis])
    dist = np.sqrt((d**2).sum(-1))
    within = dist < radius[:, None] + radius[None, :] + reach
    np.fill_diagonal(within, False)
    return {(i, j) for i, j in zip(*np.nonzero(within))}


def listed_pairs(core, length, periodic):
    """Both orientations of every listed pair; checks that each row is ascending, holds only
    partners j > i, and records the minimum image of its partner."""
    row_start, partner, image = core.neighbor_list()
    position = np.array(core.position)
    pairs = set()
    for i in range(core.count):
        row = partner[row_start[i]:row_start[i + 1]]
        assert np.all(np.diff(row) > 0) and np.all(row > i)
        codes = image[row_start[i]:row_start[i + 1]].astype(int)
        k = np.stack([codes // 9, codes // 3 % 3, codes % 3], axis=1) - 1
        expected = np.rint((position[i] - position[row]) / length) * np.array(periodic)
        assert np.array_equal(k, expected)
        pairs |= {(i, int(j)) for j in row} | {(int(j), i) for j in row}
    return pairs


def assert_touching_pairs_listed(core, length, periodic):
    """Every pair within the force range (here 0: touching) is in the half list: a vectorised
    brute-force search, fast enough to run after every step."""
    position = np.array(core.position)
    radius = np.array(core.radius)
    d = position[:, None, :] - position[None, :, :]
    for axis in range(3):
        if periodic[axis]:
            d[..., axis] -= length[axis] * np.rint(d[..., axis] / length[axis])
    i, j = np.nonzero(np.triu((d**2).sum(-1) < (radius[:, None] + radius[None, :]) ** 2, k=1))
    row_start, partner, _ = (np.array(a) for a in core.neighbor_list())
    rows = np.repeat(np.arange(core.count), np.diff(row_start))
    listed = rows.astype(np.int64) * core.count + partner   # rows hold partners j > i
    missing = ~np.isin(i.astype(np.int64) * core.count + j, listed)
    assert not missing.any(), list(zip(i[missing], j[missing]))
    return len(i)


def resting_particles(position, radius, length, periodic, force_range, skin):
    """Particles at rest in a box without gravity, their list built and sorted by bin."""
    n = len(position)
    return _core.DemSolver(
        lo=[0, 0, 0], length=length.tolist(), periodic=periodic, gravity=[0, 0, 0], stiffness=1.0,
        restitution=0.9, force_range=force_range, time_step=1e-6, skin=skin, integrator="rk2",
        sort_interval=1, position=position, velocity=np.zeros((n, 3)), radius=radius,
        inverse_mass=np.ones(n), id=np.arange(n))


@pytest.mark.parametrize("periodic", [[False, True, True], [True, True, True], [False, False, True]])
@pytest.mark.parametrize("polydisperse", [False, True])
def test_cell_list_finds_exactly_the_brute_force_pairs(rng, periodic, polydisperse):
    n = 600
    length = np.array([2e-3, 1.5e-3, 7e-4])  # z only ~3 diameters: fewer than three bins
    radius = np.full(n, 1.05e-4) * (rng.uniform(0.6, 1.0, n) if polydisperse else 1.0)
    position = rng.uniform(0, 1, (n, 3)) * length
    force_range, skin = 1e-5, 2e-5
    core = resting_particles(position, radius, length, periodic, force_range, skin)
    stored = np.array(core.position)  # storage order after the initial sort by bin
    expected = brute_force_pairs(stored, np.array(core.radius), length, periodic, force_range + skin)
    assert len(expected) > 100
    assert listed_pairs(core, length, periodic) == expected
    # That list came from the half-stencil search of bin-sorted particles; a rebuild without
    # sorting (as after a restart) searches the whole stencil and must give the same list.
    half_stencil = [np.array(a) for a in core.neighbor_list()]
    core.refresh()
    assert all(np.array_equal(a, np.array(b)) for a, b in zip(half_stencil, core.neighbor_list()))


@pytest.mark.parametrize("periodic", [[False, True, True], [True, True, False]])
def test_a_bed_one_particle_thick_finds_exactly_the_brute_force_pairs(rng, periodic):
    """A 2-D bed (one layer of spheres, one bin along z): the search takes each column's bins
    that follow one another in storage as one range, which must leave no pair out and add none."""
    n = 900
    length = np.array([4e-3, 3e-3, 2.3e-4])
    radius = np.full(n, 1.05e-4)
    position = rng.uniform(0, 1, (n, 3)) * length
    position[:, 2] = 0.5 * length[2]
    force_range, skin = 1e-5, 1.26e-4
    core = resting_particles(position, radius, length, periodic, force_range, skin)
    stored = np.array(core.position)
    expected = brute_force_pairs(stored, np.array(core.radius), length, periodic, force_range + skin)
    assert len(expected) > 1000
    assert listed_pairs(core, length, periodic) == expected


def test_lists_are_rebuilt_before_a_pair_can_be_missed(rng):
    """Particles moving fast through a gas: every pair inside the force range is listed."""
    n, length = 400, np.array([1.5e-3, 1.5e-3, 1.5e-3])
    position = rng.uniform(0, 1, (n, 3)) * length
    velocity = rng.normal(0, 0.5, (n, 3))
    core = _core.DemSolver(
        lo=[0, 0, 0], length=length.tolist(), periodic=[True, True, True], gravity=[0, 0, 0],
        stiffness=1e-9, restitution=0.9, force_range=0.0, time_step=2e-6, skin=4e-5,
        integrator="rk2", sort_interval=50, position=position, velocity=velocity,
        radius=np.full(n, 5e-5), inverse_mass=np.ones(n), id=np.arange(n))
    touching = 0
    for _ in range(140):  # after every step
        core.advance(1)
        touching += assert_touching_pairs_listed(core, length, [True] * 3)
    print("touching pairs met over the steps:", touching)
    assert touching > 100  # the check did meet touching pairs
    assert core.list_builds > 2


def test_positions_leave_a_periodic_box_by_at_most_half_the_skin(rng):
    """Positions are wrapped when lists are rebuilt; in between, the images in the list place
    partners correctly, and no centre strays further than half the skin beyond a side."""
    n, length, skin = 400, np.array([1.5e-3, 1.5e-3, 1.5e-3]), 4e-5
    core = _core.DemSolver(
        lo=[0, 0, 0], length=length.tolist(), periodic=[True, True, True], gravity=[0, 0, 0],
        stiffness=1e-9, restitution=0.9, force_range=0.0, time_step=2e-6, skin=skin,
        integrator="verlet", sort_interval=50, position=rng.uniform(0, 1, (n, 3)) * length,
        velocity=rng.normal(0, 0.5, (n, 3)), radius=np.full(n, 5e-5), inverse_mass=np.ones(n),
        id=np.arange(n))
    outside = 0
    for _ in range(60):
        builds = core.list_builds
        core.advance(1)
        position = np.array(core.position)
        assert np.all(position > -0.5 * skin) and np.all(position < length + 0.5 * skin)
        if core.list_builds > builds:  # rebuilt after this step's drift: wrapped, not moved since
            assert np.all(position >= 0) and np.all(position < length)
        outside += int(np.any((position < 0) | (position >= length)))
    assert outside > 0  # the test does exercise centres beyond a side


def test_a_bed_moving_as_a_whole_along_the_walls_needs_no_extra_rebuilds(rng):
    """Travel is bounded in a frame moving with the bed along the walled direction: adding one
    common velocity (20 m/s, 40 times the random spread) changes neither the rebuilds nor the
    completeness of the lists (a bound on the absolute travel would rebuild at every step, as
    the common velocity alone crosses the skin in one step)."""
    n, length, skin = 400, np.array([2e-2, 1.5e-3, 1.5e-3]), 4e-5
    periodic = [False, True, True]
    position = rng.uniform(0, 1, (n, 3)) * np.array([1.5e-3, 1.5e-3, 1.5e-3]) + [1e-4, 0, 0]
    velocity = rng.normal(0, 0.5, (n, 3))

    def run(common):
        core = _core.DemSolver(
            lo=[0, 0, 0], length=length.tolist(), periodic=periodic, gravity=[0, 0, 0], stiffness=1e-9,
            restitution=0.9, force_range=0.0, time_step=2e-6, skin=skin, integrator="verlet",
            sort_interval=50, position=position, velocity=velocity + [common, 0, 0],
            radius=np.full(n, 5e-5), inverse_mass=np.ones(n), id=np.arange(n))
        touching = 0
        for _ in range(140):  # after every step
            core.advance(1)
            touching += assert_touching_pairs_listed(core, length, periodic)
        assert touching > 100
        return core.list_builds

    resting = run(0.0)
    assert resting > 2
    assert run(20.0) <= resting + 1
