"""Frictional contacts with rotation (Cundall-Strack tangential spring with the Coulomb limit)
against rigid-body mechanics: a sphere sliding into rolling, oblique wall impacts in the sliding
and the sticking regimes, the conservation laws of a colliding cluster, and the springs'
history across list rebuilds, re-sorts and restarts."""

import math

import numpy as np
import pytest

from fluidbed import Case, Simulation
from fluidbed import _core

D = 1e-3
R = 0.5 * D
RHO = 2500.0
MASS = math.pi / 6 * RHO * D**3
G = 9.81
MU = 0.3
E = 0.9


def omega_n(k, reduced_mass=MASS):
    return math.sqrt(k / reduced_mass)


def core_ids(n, ids=None):
    return np.arange(n, dtype=np.int64) if ids is None else np.asarray(ids, dtype=np.int64)


def solver(position, velocity, *, k, dt, integrator="rk2", friction=MU, wall_friction=MU, gravity=G,
           periodic=(False, True, True), length=(0.01, 0.01, 0.01), force_range=0.0, skin=0.1 * D,
           sort_interval=1, ids=None, spin=None, tangential_restitution=E, rolling=0.0):
    position = np.ascontiguousarray(position, dtype=float)
    n = len(position)
    core = _core.DemSolver(
        lo=[0.0, 0.0, 0.0], length=list(length), periodic=list(periodic), gravity=[-gravity, 0.0, 0.0],
        stiffness=k, restitution=E, force_range=force_range, time_step=dt, skin=skin, integrator=integrator,
        sort_interval=sort_interval, position=position, velocity=np.ascontiguousarray(velocity, dtype=float),
        radius=np.full(n, R), inverse_mass=np.full(n, 1.0 / MASS),
        id=core_ids(n, ids),
        friction=friction, wall_friction=wall_friction, tangential_stiffness=2.0 / 7.0 * k,
        tangential_restitution=tangential_restitution, rolling_friction=rolling, wall_rolling_friction=rolling)
    if spin is not None:  # by id: the solver has sorted its rows
        given = {int(i): row for row, i in enumerate(core_ids(n, ids))}
        core.angular_velocity[...] = np.asarray(spin, dtype=float)[[given[int(i)] for i in core.id]]
        core.refresh()
    return core


# --- a sphere sliding on the floor -------------------------------------------------------------
# Thrown along y without spin, it slides: friction mu m g decelerates it and spins it up at
# 5/2 mu g / r, until v = w r at t = 2 v0 / (7 mu g), from when it rolls at 5/7 v0.

@pytest.mark.parametrize("integrator", ["rk2", "verlet"])
def test_sliding_sphere_decelerates_at_mu_g_and_rolls_at_five_sevenths(integrator):
    k = 100.0
    dt = math.pi / omega_n(k) / 50  # 50 steps per contact time
    v0 = 0.1
    resting = R - MASS * G / k
    core = solver([[resting, 0.005, 0.005]], [[0.0, v0, 0.0]], k=k, dt=dt, integrator=integrator)
    t_roll = 2 * v0 / (7 * MU * G)
    times, slip, speed = [], [], []
    while core.time < 2 * t_roll:
        core.advance(5)
        lever = core.position[0, 0]  # the contact point is on the floor
        times.append(core.time)
        speed.append(core.velocity[0, 1])
        slip.append(core.velocity[0, 1] - lever * core.angular_velocity[0, 2])
    times, slip, speed = map(np.array, (times, slip, speed))
    sliding = times < 0.5 * t_roll
    deceleration = -np.polyfit(times[sliding], speed[sliding], 1)[0]
    assert deceleration == pytest.approx(MU * G, rel=0.01)
    rolls_from = times[np.argmax(slip < 0.01 * v0)]  # slip falls at 7/2 mu g
    assert rolls_from == pytest.approx(0.99 * t_roll, rel=0.01)
    assert speed[-1] == pytest.approx(5 / 7 * v0, rel=0.01)
    assert abs(slip[-1]) < 0.01 * v0


# --- rolling resistance ------------------------------------------------------------------------
# A sphere rolling without slip on the floor at v0 meets the limited rolling torque mu_r r m g:
# with the rolling constraint (m + I / r^2) dv/dt = -mu_r m g, so it decelerates at 5/7 mu_r g and
# stops after 7 v0^2 / (10 mu_r g). The rolling spring then holds it still.

@pytest.mark.parametrize("integrator", ["rk2", "verlet"])
def test_rolling_resistance_stops_a_sphere_over_the_predicted_distance(integrator):
    k = 100.0
    dt = math.pi / omega_n(k) / 50
    v0, mu_r = 0.1, 0.05
    resting = R - MASS * G / k
    core = solver([[resting, 0.005, 0.005]], [[0.0, v0, 0.0]], k=k, dt=dt, integrator=integrator, friction=0.5,
                  wall_friction=0.5, length=(0.01, 0.05, 0.01), rolling=mu_r, spin=[[0.0, 0.0, v0 / resting]])
    stop_time = v0 / (5 / 7 * mu_r * G)
    travelled, stopped_at = 0.0, None
    while core.time < 1.3 * stop_time:
        y = core.position[0, 1]
        core.advance(20)
        travelled += (core.position[0, 1] - y + 0.025) % 0.05 - 0.025  # across the periodic side
        if stopped_at is None and core.velocity[0, 1] < 1e-3 * v0:
            stopped_at = (core.time, travelled)
    assert stopped_at is not None
    assert stopped_at[1] == pytest.approx(7 * v0**2 / (10 * mu_r * G), rel=0.02)
    assert stopped_at[0] == pytest.approx(stop_time, rel=0.02)
    assert abs(core.velocity[0, 1]) < 1e-3 * v0 and abs(travelled - stopped_at[1]) < 1e-3 * stopped_at[1]


# --- oblique impacts on a wall -----------------------------------------------------------------
# Without gravity, at normal speed vn and tangential speed vt (no spin). With k_t = 2/7 k and the
# tangential dashpot of e_t = e, the contact point's tangential motion is the normal motion scaled
# by vt / vn: F_t / F_n = 2/7 vt / vn throughout, so
#   vt / vn <= 7/2 mu: it sticks, and the contact point's tangential speed reverses to -e vt,
#                      i.e. the centre loses 2/7 (1 + e) vt;
#   vt / vn >  7/2 mu (1 + e): it slides throughout, and the centre loses mu (1 + e) vn.
# Either way the spin is w_z = -5/2 du_y / r (angular momentum about the contact point).

@pytest.mark.parametrize("integrator", ["rk2", "verlet"])
@pytest.mark.parametrize("ratio", [0.2, 0.6, 1.0, 2.5, 4.0, 8.0])
def test_oblique_impact_on_a_wall(integrator, ratio):
    vn = 0.25
    vt = ratio * vn
    k = MASS * (vn / (0.005 * R)) ** 2  # the overlap peaks at 0.5 % of r: the lever stays r
    dt = math.pi / omega_n(k) / 50
    start = R + 2 * vn * dt
    core = solver([[start, 0.005, 0.005]], [[-vn, vt, 0.0]], k=k, dt=dt, integrator=integrator, gravity=0.0)
    core.advance(int(2 * start / (vn * dt)) + 120)
    assert core.position[0, 0] > R  # the contact is over
    rebound = core.velocity[0, 0]
    assert rebound == pytest.approx(E * vn, rel=0.01)  # the normal law, for reference
    if ratio <= 3.5 * MU:
        expected_dv = -2 / 7 * (1 + E) * vt
    else:
        assert ratio > 3.5 * MU * (1 + E)  # no case in the mixed regime between the two
        expected_dv = -MU * (rebound + vn)
    du = core.velocity[0, 1] - vt
    assert du == pytest.approx(expected_dv, rel=0.01)
    assert core.angular_velocity[0, 2] == pytest.approx(-2.5 * du / R, rel=0.01)


# --- a colliding cluster ----------------------------------------------------------------------

def cluster(integrator, n_side=5, seed=3, rolling=0.0):
    """n_side^3 particles on a loose lattice in the middle of a large box, with random spins and
    velocities towards the centre: many frictional collisions, none reaching a boundary."""
    rng = np.random.default_rng(seed)
    spacing = 1.2 * D
    grid = np.arange(n_side) * spacing
    position = np.stack(np.meshgrid(grid, grid, grid, indexing="ij"), axis=-1).reshape(-1, 3)
    centre = position.mean(axis=0)
    position += 0.05 - centre
    velocity = -0.3 * (position - 0.05) / (n_side * spacing) + 0.05 * rng.standard_normal(position.shape)
    spin = 200.0 * rng.standard_normal(position.shape)
    k = 50.0
    dt = math.pi / omega_n(k, 0.5 * MASS) / 50
    core = solver(position, velocity, k=k, dt=dt, integrator=integrator, gravity=0.0, friction=0.5,
                  wall_friction=0.5, periodic=(True, True, True), length=(0.1, 0.1, 0.1),
                  force_range=0.05 * D, spin=spin, rolling=rolling)
    return core, k


def momenta(core):
    m = 1.0 / core.inverse_mass
    inertia = 0.4 * m * core.radius**2
    linear = (m[:, None] * core.velocity).sum(axis=0)
    angular = (m[:, None] * np.cross(core.position, core.velocity)).sum(axis=0) + \
        (inertia[:, None] * core.angular_velocity).sum(axis=0)
    scale_l = (m * np.linalg.norm(core.velocity, axis=1)).sum()
    scale_a = (m * np.linalg.norm(core.position, axis=1) * np.linalg.norm(core.velocity, axis=1)).sum() + \
        (inertia * np.linalg.norm(core.angular_velocity, axis=1)).sum()
    return linear, angular, scale_l, scale_a


def mechanical_energy(core, k, force_range, rolling=0.0):
    """Kinetic (translation and spin) plus the springs' energy: normal 1/2 k delta^2 of every
    pair within the force range, tangential 1/2 k_t |xi|^2 of every pair spring, rolling
    1/2 k_r |theta|^2 with k_r = 2.25 mu_r^2 R*^2 k (R* = r/2 for equal spheres)."""
    m = 1.0 / core.inverse_mass
    kinetic = 0.5 * (m * (core.velocity**2).sum(axis=1)).sum() + \
        0.5 * (0.4 * m * core.radius**2 * (core.angular_velocity**2).sum(axis=1)).sum()
    x = core.position
    gap = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=2)
    delta = 2 * R + force_range - gap[np.triu_indices(len(x), 1)]
    normal = 0.5 * k * (delta[delta > 0] ** 2).sum()
    _, xi, theta = core.pair_springs()
    k_r = 2.25 * rolling**2 * (0.5 * R) ** 2 * k
    return kinetic + normal + 0.5 * (2 / 7 * k) * (xi**2).sum() + 0.5 * k_r * (theta**2).sum()


# Velocity Verlet conserves angular momentum to round-off: a drift leaves x x v unchanged, and a
# kick's forces at one configuration have no net torque (pair forces are opposite, and the
# levers of the tangential force sum to the centre distance). The midpoint rule evaluates the
# forces at the midpoint but applies them to x_n x v: its orbital momentum moves at O(dt^2) of
# the torques' scale (1e-10 of the total here), far below what a missing spin or lever shows.
@pytest.mark.parametrize("rolling", [0.0, 0.1])
@pytest.mark.parametrize("integrator, angular_tolerance", [("rk2", 1e-8), ("verlet", 1e-13)])
def test_a_frictional_cluster_conserves_momentum_and_loses_energy(integrator, angular_tolerance, rolling):
    core, k = cluster(integrator, rolling=rolling)
    linear0, angular0, scale_l, scale_a = momenta(core)
    energy = [mechanical_energy(core, k, 0.05 * D, rolling)]
    spun_down = 0
    for _ in range(40):
        core.advance(25)
        linear, angular, _, _ = momenta(core)
        assert np.abs(linear - linear0).max() < 1e-13 * scale_l
        assert np.abs(angular - angular0).max() < angular_tolerance * scale_a
        energy.append(mechanical_energy(core, k, 0.05 * D, rolling))
        spun_down += len(core.pair_springs()[0])
    energy = np.array(energy)
    assert spun_down > 100  # frictional contacts were active along the way
    assert np.all(np.diff(energy) <= 1e-9 * energy[0])
    assert energy[-1] < 0.9 * energy[0]


# --- history across rebuilds, re-sorts and restarts -------------------------------------------

def glancing_pair(integrator, skin, ids=(0, 1)):
    """Two spheres meeting off-centre, with spin: one long frictional contact."""
    k = 20.0
    dt = math.pi / omega_n(k, 0.5 * MASS) / 50
    position = [[0.005, 0.005 - 0.6 * D, 0.005 - 0.3 * D], [0.005, 0.005 + 0.6 * D, 0.005 + 0.3 * D]]
    velocity = [[0.02, 0.05, 0.0], [-0.02, -0.05, 0.0]]
    spin = [[0.0, 0.0, 100.0], [50.0, 0.0, 0.0]]
    if ids[0] > ids[1]:  # the same bodies, stored the other way round
        position, velocity, spin = position[::-1], velocity[::-1], spin[::-1]
    core = solver(position, velocity, k=k, dt=dt, integrator=integrator, gravity=0.0, periodic=(True, True, True),
                  force_range=0.05 * D, skin=skin, ids=sorted(ids, reverse=ids[0] > ids[1]), spin=spin)
    return core


def by_id(core, name):
    return np.asarray(getattr(core, name))[np.argsort(core.id)]


@pytest.mark.parametrize("integrator", ["rk2", "verlet"])
def test_a_contact_keeps_its_spring_across_rebuilds_and_storage_order(integrator):
    steps = 400
    reference = glancing_pair(integrator, skin=2.0 * D)  # one list for the whole contact
    reference.advance(steps)
    assert reference.list_builds == 2  # at construction and at the refresh after the spins were set
    rebuilt = glancing_pair(integrator, skin=1e-3 * D)  # a build every few steps
    rebuilt.advance(steps)
    assert rebuilt.list_builds > 20
    swapped = glancing_pair(integrator, skin=1e-3 * D, ids=(1, 0))  # rows and partners exchanged
    swapped.advance(steps)
    for other in (rebuilt, swapped):  # a pair evaluated from either side gives opposite forces bit for bit
        for name in ("position", "velocity", "angular_velocity"):
            assert np.array_equal(by_id(other, name), by_id(reference, name))
    # the contact was frictional: the spins changed
    assert np.abs(by_id(reference, "angular_velocity") - [[0.0, 0.0, 100.0], [50.0, 0.0, 0.0]]).max() > 1.0


def sliders(integrator, skin):
    """Spheres sliding on the floor in opposite directions along y, in lanes apart in z: wall
    contacts that last while the spheres pass each other in storage (bin) order."""
    k = 20.0
    dt = math.pi / omega_n(k, MASS) / 50
    position = [[R - 1e-3 * D, 0.004 + 2e-3 * (i % 2), 0.004 + 1.5e-3 * i] for i in range(4)]
    velocity = [[0.0, 0.3 * (1 - 2 * (i % 2)), 0.01 * (i - 1.5)] for i in range(4)]
    return solver(position, velocity, k=k, dt=dt, integrator=integrator, skin=skin, rolling=0.05)


@pytest.mark.parametrize("integrator", ["rk2", "verlet"])
def test_wall_springs_survive_rebuilds_and_re_sorts(integrator):
    steps = 600
    reference = sliders(integrator, skin=5.0 * D)  # one list and one order for most of the run
    reference.advance(steps)
    assert reference.list_builds <= 2
    rebuilt = sliders(integrator, skin=1e-3 * D)  # a build and a re-sort every few steps
    first_order = np.asarray(rebuilt.id).copy()
    rebuilt.advance(steps)
    assert rebuilt.list_builds > 20
    assert not np.array_equal(np.asarray(rebuilt.id), first_order)  # the spheres changed places in storage
    for name in ("position", "velocity", "angular_velocity"):
        assert np.array_equal(by_id(rebuilt, name), by_id(reference, name))
    # the floor's friction acted: the spheres spun up
    assert np.abs(by_id(reference, "angular_velocity")).max() > 1.0


def frictional_bed(integrator, rolling=0.0):
    return Case.load("demo-2d", [f"time.integrator='{integrator}'", "gas.enabled=false", "particles.friction=0.4",
                                 "particles.wall_friction=0.6", f"particles.rolling_friction={rolling}",
                                 "output.snapshot_interval=0", "output.checkpoint_interval=0"])


@pytest.mark.parametrize("integrator, rolling", [("rk2", 0.0), ("verlet", 0.0), ("rk2", 0.1), ("verlet", 0.1)])
def test_a_frictional_restart_mid_contact_is_bit_for_bit(tmp_path, integrator, rolling):
    case = frictional_bed(integrator, rolling)
    whole = Simulation(case, run_dir=tmp_path / "whole")
    whole.run(steps=500, progress=False)
    first = Simulation(case, run_dir=tmp_path / "split")
    first.run(steps=287, progress=False)
    springs = len(first._core.pair_springs()[0])
    first.close()
    second = Simulation.restart(tmp_path / "split")
    second.run(steps=213, progress=False)
    assert springs > 100  # the checkpoint caught contacts under way
    for name in ("position", "velocity", "angular_velocity"):
        assert np.array_equal(second.particles.sorted_by_id(name), whole.particles.sorted_by_id(name))
    assert np.abs(whole.particles.angular_velocity).max() > 0.0
    if rolling:
        assert np.abs(first._core.pair_springs()[2]).max() > 0.0  # rolling springs were saved mid-contact
    whole.close()
    second.close()


def test_snapshots_of_a_frictional_run_hold_the_spins(tmp_path):
    from fluidbed.io import read_snapshot
    sim = Simulation(frictional_bed("rk2"), run_dir=tmp_path / "run")
    sim.run(steps=200, progress=False)
    sim.close()
    snapshots = sorted((tmp_path / "run" / "snapshots").glob("*.h5"))
    last = read_snapshot(snapshots[-1])
    spin_by_id = last["particles"]["angular_velocity"][np.argsort(last["particles"]["id"])]
    assert np.array_equal(spin_by_id, sim.particles.sorted_by_id("angular_velocity"))
    assert '<Attribute Name="angular_velocity"' in (tmp_path / "run" / "snapshots.xdmf").read_text()


def test_rolling_resistance_needs_sliding_friction():
    from fluidbed.case import CaseError
    with pytest.raises(CaseError, match="particles.rolling_friction.*0.1.*needs particles.friction > 0"):
        Case.load("demo-2d", ["particles.rolling_friction=0.1"])


def test_friction_cannot_be_negative():
    from fluidbed.case import CaseError
    with pytest.raises(CaseError, match="particles.friction.*-0.1.*>= 0"):
        Case.load("demo-2d", ["particles.friction=-0.1"])
    with pytest.raises(CaseError, match="particles.tangential_restitution"):
        Case.load("demo-2d", ["particles.friction=0.3", "particles.tangential_restitution=0"])


@pytest.mark.parametrize("integrator", ["rk2", "verlet"])
def test_steps_taken_one_call_at_a_time_give_the_same_bits(integrator):
    # Verlet's drift is fused into the previous step's kick within one advance() call
    together, _ = cluster(integrator)
    together.advance(300)
    single, _ = cluster(integrator)
    for _ in range(300):
        single.advance(1)
    for name in ("position", "velocity", "angular_velocity"):
        assert np.array_equal(by_id(single, name), by_id(together, name))


def test_frictional_results_do_not_depend_on_thread_count():
    case = Case.load("demo-3d", ["gas.enabled=false", "particles.friction=0.5", "particles.rolling_friction=0.05"])
    threads = _core.max_threads()
    runs = []
    try:
        for n in (1, 2):
            _core.set_threads(n)
            sim = Simulation(case)
            sim.run(steps=300, progress=False)  # 4,913 particles: the sweep runs in blocks on each thread
            runs.append(sim)
    finally:
        _core.set_threads(threads)
    for name in ("position", "velocity", "angular_velocity"):
        assert np.array_equal(runs[0].particles.sorted_by_id(name), runs[1].particles.sorted_by_id(name))
