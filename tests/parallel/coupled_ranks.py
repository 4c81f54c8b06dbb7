"""Run under mpirun by test_coupled_ranks.py (and on one process as the reference): a coupled
bed (particles, gas and the exchange between them) for a number of gas steps; rank 0 writes the
particles (in id order) and the whole gas grid to OUT.npz.

    coupled_ranks.py CASE GAS_STEPS OUT [KEY=VALUE ...]
"""

import sys

import numpy as np

from fluidbed import Case, Simulation

case_name, gas_steps, out = sys.argv[1], int(sys.argv[2]), sys.argv[3]
case = Case.load(case_name, ["numerics.threads=1", "numerics.sort_interval=1", *sys.argv[4:]])
sim = Simulation(case)
sim.run(steps=gas_steps * case.time.particle_substeps, progress=False)
# Conservation across the seams, every rank's share summed: the force the gas received
# (interphase_force on the faces times the cell volume) is the particles' explicit part, and the
# mollified solid volume is the particles' volume (each particle's weights sum to one, Eq. 19).
coupling, ranks = sim.coupling, sim.ranks
gas = coupling.gas
received = np.array([ranks.total(float(np.sum(gas.interphase_force[c]))) for c in range(3)]) * coupling.cell_volume
explicit = coupling.explicit_total
scale = np.abs(explicit).max()
solid = ranks.total(float(np.sum(1.0 - np.asarray(gas.volume_fraction)))) * coupling.cell_volume
volume = ranks.total(float(np.sum(4.0 / 3.0 * np.pi * np.asarray(sim.particles.radius) ** 3)))
if ranks.root:
    print(f"momentum received / given - 1: {np.abs(received - explicit).max() / scale:.2e}")
    print(f"solid volume mollified / particles' - 1: {abs(solid / volume - 1):.2e}")
state = sim.state()  # collective: rows gathered in the common order, the gas grid whole
diagnostics = sim.coupling_diagnostics
if state is not None:
    order = np.argsort(state["id"])
    particles = {k: np.asarray(state[k])[order] for k in ("id", "position", "velocity")}
    gas = {k: np.asarray(v) for k, v in state.items() if k.startswith("gas_") and np.ndim(v) == 3}
    rows = {f"diagnostic_{k}": np.asarray(v) for k, v in diagnostics.items()}
    np.savez(out, **particles, **gas, **rows)
print(f"ok {sim.ranks.rank}")
