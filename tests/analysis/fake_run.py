"""A small fake simulation carrying synthetic fields, as the hook protocol describes it."""

from types import SimpleNamespace

import numpy as np

from fluidbed.analysis.grid import Grid
from synthetic import DENSE, paint_ellipsoid

LENGTH = (0.06, 0.03, 0.03 / 60)
CELLS = (120, 60, 1)
GAS_SPEED = 0.3
RISE = 0.15  # bubble rise velocity [m/s]
BED = 0.04  # bed height [m]


def fields_at(time, grid):
    eps = np.full(grid.cells, DENSE)
    x = grid.centres(0)
    eps[x > BED] = 1.0  # freeboard
    paint_ellipsoid(eps, grid, np.array([0.008 + RISE * time, 0.0151, 0.0]), (0.003, 0.003), np.eye(2))
    vel = np.zeros(grid.cells + (3,))
    vel[..., 0] = GAS_SPEED
    return {"volume_fraction": eps, "velocity": vel, "pressure": np.zeros(grid.cells)}


def fake_sim(run_dir, n_particles=2000, seed=0, with_gas=True):
    grid = Grid(lo=[0, 0, 0], length=LENGTH, cells=CELLS)
    rng = np.random.default_rng(seed)
    pos = np.column_stack([rng.uniform(0, BED, n_particles), rng.uniform(0, LENGTH[1], n_particles),
                           np.full(n_particles, LENGTH[2] / 2)])
    sim = SimpleNamespace(
        time=0.0, step=0, case={"domain": {"periodic": [False, True, True]}}, run_dir=run_dir,
        particles=SimpleNamespace(position=pos, velocity=np.zeros_like(pos),
                                  diameter=np.full(n_particles, 2.1e-4),
                                  id=np.arange(n_particles)),
        grid=SimpleNamespace(lo=grid.lo, length=grid.length, cells=grid.cells, spacing=grid.spacing),
        fields=fields_at(0.0, grid) if with_gas else None)
    return sim, grid


def advance(sim, grid, dt, rng):
    sim.time += dt
    sim.step += 1
    sim.particles.velocity = rng.normal(0, 0.05, sim.particles.position.shape)
    if sim.fields is not None:
        sim.fields = fields_at(sim.time, grid)
