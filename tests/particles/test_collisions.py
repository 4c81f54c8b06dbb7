"""Binary head-on collisions against the linear spring-dashpot solution (Eqs. 14-15, 21)."""

import math

import numpy as np
import pytest

from fluidbed import Simulation

D = 2.1e-4
RHO = 3300.0
MASS = math.pi / 6 * RHO * D**3
K = 3.0
SPEED = 0.05  # each particle, m/s


def contact_duration(reduced_mass, e):
    """Duration of a linear spring-dashpot contact with the damping of Eq. 15: the damping ratio
    is zeta = -ln e / sqrt(pi^2 + ln^2 e), so t_c = pi / (omega_0 sqrt(1 - zeta^2)) =
    sqrt((pi^2 + ln^2 e) m / k), and the speed after it is exactly e times the speed before."""
    return math.sqrt((math.pi**2 + math.log(e) ** 2) * reduced_mass / K)


def _pair_sim(small_case, e, dt, integrator, phase=0.0):
    case = small_case(particles__restitution=e, particles__stiffness=K, time__time_step=dt,
                      time__integrator=integrator)
    lam = case.particles.force_range
    gap = 0.2 * D + phase * 2 * SPEED * dt  # phase of the contact onset within a step
    y0 = 0.002 - 0.5 * (D + lam + gap)
    position = np.array([[0.002, y0, 0.002], [0.002, 0.004 - y0, 0.002]])
    velocity = np.array([[0.0, SPEED, 0.0], [0.0, -SPEED, 0.0]])
    return Simulation(case, particles={"position": position, "velocity": velocity})


def _wall_sim(small_case, e, dt, integrator, phase=0.0):
    case = small_case(particles__restitution=e, particles__stiffness=K, time__time_step=dt,
                      time__integrator=integrator)
    lam = case.particles.force_range
    position = np.array([[0.5 * D + lam + 0.2 * D + phase * SPEED * dt, 0.002, 0.002]])
    velocity = np.array([[-SPEED, 0.0, 0.0]])
    return Simulation(case, particles={"position": position, "velocity": velocity})


def _collide(sim, steps):
    v_before = sim.particles.velocity.copy()
    sim.run(steps=steps, progress=False)
    contact_steps = np.count_nonzero(sim.diagnostics["max_overlap_ratio"] > 0)
    return v_before, sim.particles.velocity.copy(), contact_steps * sim.time_step


def reduced_mass(kind):
    return MASS / 2 if kind == "pair" else MASS  # a wall is a partner of infinite mass


def measure(kind, small_case, e, dt, integrator, phase=0.0):
    tc = contact_duration(reduced_mass(kind), e)
    sim = (_pair_sim if kind == "pair" else _wall_sim)(small_case, e, dt, integrator, phase)
    # the approach takes 0.2 D / (2 SPEED) (pair) or 0.2 D / SPEED (wall), then one contact
    steps = int((0.2 * D / SPEED + 2 * tc) / dt) + 10
    before, after, measured_tc = _collide(sim, steps)
    if kind == "pair":
        restitution = abs(after[0, 1] - after[1, 1]) / abs(before[0, 1] - before[1, 1])
    else:
        restitution = abs(after[0, 0]) / abs(before[0, 0])
    return restitution, measured_tc, tc


# Largest restitution error at 200 steps per contact (docs/particles.md): rk2 is second order;
# velocity Verlet's dashpot sees the half-step velocity, an error first order in dt that only
# strong damping makes visible (+-0.36 % at e = 0.5, halving with dt).
RESOLVED_TOLERANCE = {("rk2", 0.5): 2e-4, ("rk2", 0.9): 2e-4, ("rk2", 0.99): 2e-4,
                      ("verlet", 0.5): 4e-3, ("verlet", 0.9): 1e-4, ("verlet", 0.99): 1e-4}


@pytest.mark.parametrize("integrator", ["rk2", "verlet"])
@pytest.mark.parametrize("kind", ["pair", "wall"])
@pytest.mark.parametrize("e", [0.5, 0.9, 0.99])
def test_resolved_contact_matches_spring_dashpot(small_case, kind, e, integrator):
    dt = contact_duration(reduced_mass(kind), e) / 200
    restitution, measured_tc, tc = measure(kind, small_case, e, dt, integrator)
    assert restitution == pytest.approx(e, rel=RESOLVED_TOLERANCE[integrator, e])
    # the contact lasts t_c: counted in whole steps, 1 % is two steps of 200
    assert measured_tc == pytest.approx(tc, rel=0.01)


# Restitution error at dt = tau_col / 5 over eight onset phases, in percent: mean, lowest,
# highest (the table of docs/particles.md).
PAPER_RESOLUTION = {
    ("rk2", "pair", 0.5): (-2.0, -5.2, 14.2), ("rk2", "pair", 0.9): (1.6, -0.9, 4.5),
    ("rk2", "pair", 0.99): (2.2, 0.5, 3.7), ("verlet", "pair", 0.5): (-2.3, -10.8, 10.9),
    ("verlet", "pair", 0.9): (0.0, -1.9, 2.6), ("verlet", "pair", 0.99): (0.0, -1.4, 1.2),
    ("rk2", "wall", 0.5): (0.2, -10.4, 2.5), ("rk2", "wall", 0.9): (0.5, 0.4, 0.6),
    ("rk2", "wall", 0.99): (0.8, 0.7, 0.9), ("verlet", "wall", 0.5): (-2.2, -2.2, -2.2),
    ("verlet", "wall", 0.9): (0.0, -0.1, 0.1), ("verlet", "wall", 0.99): (0.0, -0.2, 0.2)}


@pytest.mark.parametrize("integrator", ["rk2", "verlet"])
@pytest.mark.parametrize("kind", ["pair", "wall"])
@pytest.mark.parametrize("e", [0.5, 0.9, 0.99])
def test_paper_resolution_restitution_within_documented_errors(small_case, kind, e, integrator, capsys):
    """With 7.9 steps per contact the outcome depends on where in a step the contact starts:
    over eight onset phases the mean and the range of the error stay within the documented
    ones (to the table's rounding, 0.1 point; an error closer to zero passes), so the mean is
    within 2.5 % of e and, for e >= 0.9, every single collision within 5 %."""
    dt = 2.0 * math.sqrt(0.5 * MASS / K) / 5.0  # dt = tau_col / 5 (Eq. 21) for a pair
    errors = 100 * np.array([measure(kind, small_case, e, dt, integrator, phase)[0] / e - 1.0
                             for phase in np.arange(8) / 8])
    with capsys.disabled():
        print(f"\n  {integrator:6s} {kind:4s} e = {e}: restitution error mean {errors.mean():+.2f} %, "
              f"range [{errors.min():+.2f}, {errors.max():+.2f}] %")
    mean, lowest, highest = PAPER_RESOLUTION[integrator, kind, e]
    assert abs(errors.mean()) <= abs(mean) + 0.1
    assert errors.min() >= min(lowest, 0.0) - 0.1
    assert errors.max() <= max(highest, 0.0) + 0.1
    assert abs(errors.mean()) < 2.5
    if e >= 0.9:
        assert np.max(np.abs(errors)) < 5.0
