"""Binary head-on collisions against the linear spring-dashpot solution (Eqs. 14-15, 21)."""

import math

import numpy as np
import pytest

from fluidbed import Simulation
from fluidbed.simulation import contact_duration

D = 2.1e-4
RHO = 3300.0
MASS = math.pi / 6 * RHO * D**3
K = 3.0
SPEED = 0.05  # each particle, m/s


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


def measure(kind, small_case, e, dt, integrator, phase=0.0):
    reduced_mass = MASS / 2 if kind == "pair" else MASS
    tc = contact_duration(K, reduced_mass, e)
    sim = (_pair_sim if kind == "pair" else _wall_sim)(small_case, e, dt, integrator, phase)
    # the approach takes 0.2 D / (2 SPEED) (pair) or 0.2 D / SPEED (wall), then one contact
    steps = int((0.2 * D / SPEED + 2 * tc) / dt) + 10
    before, after, measured_tc = _collide(sim, steps)
    if kind == "pair":
        restitution = abs(after[0, 1] - after[1, 1]) / abs(before[0, 1] - before[1, 1])
    else:
        restitution = abs(after[0, 0]) / abs(before[0, 0])
    return restitution, measured_tc, tc


@pytest.mark.parametrize("integrator", ["rk2", "verlet"])
@pytest.mark.parametrize("kind", ["pair", "wall"])
@pytest.mark.parametrize("e", [0.5, 0.9, 0.99])
def test_resolved_contact_matches_spring_dashpot(small_case, kind, e, integrator):
    reduced_mass = MASS / 2 if kind == "pair" else MASS
    dt = contact_duration(K, reduced_mass, e) / 200  # >= 50 steps per contact
    restitution, measured_tc, tc = measure(kind, small_case, e, dt, integrator)
    assert restitution == pytest.approx(e, rel=0.01)
    assert measured_tc == pytest.approx(tc, rel=0.01)


@pytest.mark.parametrize("integrator", ["rk2", "verlet"])
@pytest.mark.parametrize("kind", ["pair", "wall"])
@pytest.mark.parametrize("e", [0.5, 0.9, 0.99])
def test_paper_resolution_restitution_within_five_percent(small_case, kind, e, integrator, capsys):
    """With 7.9 steps per contact the outcome depends on where in a step the contact starts:
    over eight onset phases, the mean restitution stays within 5 % of e, and so does every
    single collision for e >= 0.9 (for e = 0.5 the worst phase is reported)."""
    dt = 2.0 * math.sqrt(0.5 * MASS / K) / 5.0  # dt = tau_col / 5 (Eq. 21) for a pair
    errors = np.array([measure(kind, small_case, e, dt, integrator, phase)[0] / e - 1.0
                       for phase in np.arange(8) / 8])
    with capsys.disabled():
        print(f"\n  {integrator:6s} {kind:4s} e = {e}: restitution error mean {100 * errors.mean():+.2f} %, "
              f"range [{100 * errors.min():+.2f}, {100 * errors.max():+.2f}] %")
    assert abs(errors.mean()) < 0.05
    if e >= 0.9:
        assert np.max(np.abs(errors)) < 0.05
