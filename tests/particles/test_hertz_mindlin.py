"""Hertz-Mindlin contacts (particles.contact_law = 'hertz_mindlin') against Hertz's impact
theory: the contact lasts 2.87 (m*^2 / (R* E*^2 v))^(1/5), shorter for faster impacts (the
linear spring's does not depend on the speed), and the dashpot of Tsuji et al. gives the
restitution it is set for at any speed."""

import math

import numpy as np
import pytest

from fluidbed import Case
from fluidbed import _core
from fluidbed.case import CaseError

D = 1e-3
R = 0.5 * D
MASS = math.pi / 6 * 2500.0 * D**3
YOUNG, POISSON = 1e7, 0.3
EFFECTIVE_YOUNG = YOUNG / (2 * (1 - POISSON**2))


def hertz_duration(speed):
    return 2.87 * ((0.5 * MASS) ** 2 / (0.5 * R * EFFECTIVE_YOUNG**2 * speed)) ** 0.2


def head_on(restitution, speed, integrator, dt):
    """Two spheres approaching at relative speed `speed`; returns (contact duration, rebound / speed)."""
    position = np.array([[0.005, 0.005 - R - speed * dt, 0.005], [0.005, 0.005 + R + speed * dt, 0.005]])
    velocity = np.array([[0.0, 0.5 * speed, 0.0], [0.0, -0.5 * speed, 0.0]])
    core = _core.DemSolver(
        lo=[0, 0, 0], length=[0.01] * 3, periodic=[True] * 3, gravity=[0.0, 0.0, 0.0], stiffness=1.0,
        restitution=restitution, force_range=0.0, time_step=dt, skin=0.1 * D, integrator=integrator, sort_interval=1,
        position=position, velocity=velocity, radius=np.full(2, R), inverse_mass=np.full(2, 1 / MASS),
        id=np.arange(2, dtype=np.int64), contact_law="hertz_mindlin", young_modulus=YOUNG, poisson_ratio=POISSON)
    touching = 0
    for _ in range(int(2.5 * hertz_duration(speed) / dt) + 4):
        core.advance(1)
        touching += np.linalg.norm(core.position[0] - core.position[1]) < D
    return touching * dt, (core.velocity[1, 1] - core.velocity[0, 1]) / speed


@pytest.mark.parametrize("integrator", ["rk2", "verlet"])
def test_a_hertz_impact_lasts_as_hertz_predicts(integrator):
    fast, slow = 0.2, 0.0125
    dt = hertz_duration(fast) / 100  # 100 steps in the fast contact
    fast_duration, _ = head_on(0.99, fast, integrator, dt)
    slow_duration, _ = head_on(0.99, slow, integrator, dt)
    assert fast_duration == pytest.approx(hertz_duration(fast), rel=0.02)
    assert slow_duration == pytest.approx(hertz_duration(slow), rel=0.02)
    assert slow_duration / fast_duration == pytest.approx(16 ** 0.2, rel=0.02)  # 1.74: a linear spring gives 1


@pytest.mark.parametrize("integrator", ["rk2", "verlet"])
@pytest.mark.parametrize("restitution", [0.5, 0.7, 0.9])
def test_the_hertz_dashpot_gives_its_restitution_at_any_speed(integrator, restitution):
    for speed in (0.2, 0.0125):
        dt = hertz_duration(speed) / 100
        _, rebound = head_on(restitution, speed, integrator, dt)
        assert rebound == pytest.approx(restitution, rel=0.005)


def test_hertz_needs_a_young_modulus_and_a_resolved_contact():
    with pytest.raises(CaseError, match="particles.young_modulus.*must be given"):
        Case.load("demo-2d", ["particles.contact_law='hertz_mindlin'"])
    with pytest.raises(CaseError, match="time.time_step.*Hertz contact"):
        Case.load("demo-2d", ["particles.contact_law='hertz_mindlin'", "particles.young_modulus=1e9",
                              "time.time_step=2e-5"])
    case = Case.load("demo-2d", ["particles.contact_law='hertz_mindlin'", "particles.young_modulus=1e7"])
    assert case.time.time_step < 2.1e-5  # derived for the contact at time.velocity_scale
