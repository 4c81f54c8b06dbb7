"""Walls on every side: a closed, shaken box of frictional particles keeps them all, and the
walled pseudo-2-D slab case (slab-3d) runs with no-slip gas walls and frictional particle walls."""

import math

import numpy as np
import pytest

from fluidbed import Case, Simulation
from fluidbed import _core

D = 1e-3
R = 0.5 * D
MASS = math.pi / 6 * 2500.0 * D**3


@pytest.mark.parametrize("integrator", ["rk2", "verlet"])
def test_a_closed_shaken_box_keeps_every_particle(integrator):
    rng = np.random.default_rng(7)
    side = 8 * D
    grid = (np.arange(5) + 0.75) * 1.5 * D
    position = np.stack(np.meshgrid(grid, grid, grid, indexing="ij"), axis=-1).reshape(-1, 3)
    k = 200.0
    dt = math.pi / math.sqrt(k / (0.5 * MASS)) / 30
    core = _core.DemSolver(
        lo=[0, 0, 0], length=[side] * 3, periodic=[False, False, False], gravity=[-9.81, 0.0, 0.0],
        stiffness=k, restitution=0.8, force_range=0.05 * D, time_step=dt, skin=0.2 * D, integrator=integrator,
        sort_interval=1, position=position, velocity=0.3 * rng.standard_normal(position.shape),
        radius=np.full(len(position), R), inverse_mass=np.full(len(position), 1.0 / MASS),
        id=np.arange(len(position), dtype=np.int64), max_overlap_ratio=0.5, friction=0.4, wall_friction=0.4,
        tangential_stiffness=2 / 7 * k, tangential_restitution=0.8)
    deepest = 0.0
    for shake in range(10):
        core.velocity[...] += 0.3 * rng.standard_normal(core.velocity.shape)  # a kick in every direction
        for _ in range(10):
            core.advance(100)
            assert core.health[0] == "none"
            x = core.position
            deepest = max(deepest, (R - x).max(), (x - (side - R)).max())  # how far a surface went into a wall
            assert np.all(x > 0.0) and np.all(x < side)  # no centre ever beyond a wall
    assert core.step == 10_000 and core.count == len(position)
    assert sorted(core.id) == list(range(len(position)))
    assert deepest < 0.5 * D and np.abs(core.angular_velocity).max() > 0.0


def test_the_walled_slab_runs_with_no_slip_gas_and_frictional_walls():
    case = Case.load("slab-3d", ["output.snapshot_interval=0", "output.checkpoint_interval=0",
                                 "analysis.enabled=false"])
    assert case.periodic == [False, False, False] and case.gas.wall == "no_slip"
    sim = Simulation(case)
    assert sim.coupling.gas.boundary_lo == ("inflow", "noslip_wall", "noslip_wall")
    assert sim.coupling.gas.boundary_hi == ("outflow", "noslip_wall", "noslip_wall")
    assert sim.coupling.gas.pressure_solver == "multigrid-cg"
    sim.run(steps=100, progress=False)
    x = sim.particles.position
    assert np.all(x[:, 1:] > 0.0) and np.all(x[:, 1] < case.box_length[1]) and np.all(x[:, 2] < case.box_length[2])
    assert np.abs(sim.particles.angular_velocity).max() > 0.0
    # the gas sticks to the front and back walls: its rise speed in the cells beside them is
    # below that of the middle cells
    u = sim.coupling.gas.superficial_velocity[0]
    assert np.abs(u[:, :, [0, -1]]).mean() < np.abs(u[:, :, 1:-1]).mean()
    sim.close()


def test_an_unknown_gas_wall_condition_is_refused():
    from fluidbed.case import CaseError
    with pytest.raises(CaseError, match="gas.wall.*sticky.*'slip' or 'no_slip'"):
        Case.load("slab-3d", ["gas.wall='sticky'"])
