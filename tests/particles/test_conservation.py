"""Conservation in an isolated periodic system without gravity (design §5)."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from fluidbed import _core

D = 2.1e-4
K = 3.0
LENGTH = 1.6e-3


def make_gas(rng, integrator, n=300, e=0.9, dt=5e-7):
    position = rng.uniform(0, LENGTH, (n, 3))
    # push overlapping starts apart by keeping a sparse random subset
    tree = cKDTree(position, boxsize=LENGTH)
    keep = np.ones(n, bool)
    for i, j in sorted(tree.query_pairs(1.1 * D)):
        if keep[i] and keep[j]:
            keep[j] = False
    position = position[keep]
    n = len(position)
    velocity = rng.normal(0, 0.3, (n, 3))
    mass = np.pi / 6 * 3300 * D**3 * rng.uniform(0.5, 2.0, n)
    return _core.DemSolver(
        lo=[0, 0, 0], length=[LENGTH] * 3, periodic=[True] * 3, gravity=[0, 0, 0], stiffness=K,
        restitution=e, force_range=0.05 * D, time_step=dt, skin=0.1 * D, integrator=integrator,
        sort_interval=100, position=position, velocity=velocity, radius=np.full(n, D / 2),
        inverse_mass=1 / mass, id=np.arange(n))


def momentum(core):
    return (np.array(core.velocity) / np.array(core.inverse_mass)[:, None]).sum(axis=0)


def elastic_energy(core):
    """Sum of k delta^2 / 2 over contacts, delta = r_a + r_b + lambda - d_ab (Eq. 14)."""
    pos = np.array(core.position) % LENGTH
    reach = D + 0.05 * D
    pairs = cKDTree(pos, boxsize=LENGTH).query_pairs(reach, output_type="ndarray")
    d = pos[pairs[:, 0]] - pos[pairs[:, 1]]
    d -= LENGTH * np.rint(d / LENGTH)
    delta = reach - np.sqrt((d**2).sum(1))
    return 0.5 * K * np.sum(delta**2)


def particle_momenta(core):
    return np.array(core.velocity) / np.array(core.inverse_mass)[:, None]


@pytest.mark.parametrize("integrator", ["rk2", "verlet"])
def test_momentum_conserved_to_round_off(rng, integrator):
    """Newton's third law in every contact: the total momentum stays put to round-off while the
    contacts (Eq. 14) redistribute it among the particles."""
    core = make_gas(rng, integrator)
    p0 = momentum(core)
    start = {int(i): p for i, p in zip(np.array(core.id), particle_momenta(core))}
    scale = np.abs(particle_momenta(core)).sum()
    core.advance(2000)
    drift = np.abs(momentum(core) - p0).max()
    assert drift < 1e-13 * scale
    # contacts did happen: some pair is compressed on most steps (seen on 99 % of them) ...
    overlap = core.step_diagnostics()["max_overlap_ratio"]
    assert np.count_nonzero(overlap > 0) > 0.5 * len(overlap)
    # ... and they moved momentum between particles: each particle's momentum changed by, on
    # the sum, more than half of what they started with (seen 0.90; sorting reorders storage:
    # match ids)
    exchanged = sum(np.abs(p - start[int(i)]).sum() for i, p in zip(np.array(core.id), particle_momenta(core)))
    assert exchanged > 0.5 * scale


@pytest.mark.parametrize("integrator", ["rk2", "verlet"])
def test_energy_never_increases(rng, integrator):
    """Kinetic plus elastic energy decreases through dissipative collisions; kinetic energy
    after the run is below its start (contacts are resolved: ~90 steps each)."""
    core = make_gas(rng, integrator)
    ke0 = core.kinetic_energy()
    energies = []
    for _ in range(60):
        core.advance(50)
        energies.append(core.kinetic_energy() + elastic_energy(core))
    energies = np.array(energies)
    assert np.all(np.diff(energies) <= 1e-9 * ke0)
    assert energies[-1] < 0.9 * ke0
