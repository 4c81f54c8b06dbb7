"""Run under mpirun by test_coupled_ranks.py: the minimum-fluidization balance of
tests/coupling/test_minimum_fluidization.py on several ranks (the lateral direction cut). A bed
settled without gas is held at 0.6 U* (fixed: its pressure drop is the Beetstra drag at the
settled packing, computed in that test independently of the package's drag code) and at
1.5 U* (floating: its pressure drop is its weight per area). Rank 0 prints both ratios; every
rank prints 'ok <rank>'."""

import math
import sys
from pathlib import Path

import numpy as np
from mpi4py import MPI
from scipy.optimize import brentq

sys.path.insert(0, str(Path(__file__).parents[1] / "coupling"))
from test_minimum_fluidization import case_with, fixed_bed_pressure_drop, settled_gas_fraction  # noqa: E402

from fluidbed import Simulation  # noqa: E402

comm = MPI.COMM_WORLD
options = {"numerics": {"sort_interval": 1, "threads": 1}}
dry = Simulation(case_with(gas={"enabled": False}, time={"end_time": 0.06}, **options))
dry.run(progress=False)
state = comm.bcast(dry.state(), root=0)  # every particle, on every rank
case = case_with(**options)
position = np.array(state["position"])
for axis in (1, 2):  # folded into the box, as a snapshot stores them
    position[:, axis] = np.mod(position[:, axis], case.box_length[axis])
settled = {"position": position, "velocity": np.zeros_like(position)}

p, g = case.particles, case.gas
count = len(position)
area = case.box_length[1] * case.box_length[2]
weight = count * math.pi / 6 * p.diameter**3 * (p.density - g.density) * case.physics.gravity / area
eps_bed = settled_gas_fraction(position, case)
u_star = brentq(lambda U: fixed_bed_pressure_drop(U, eps_bed, count, case) - weight, 1e-6, 5.0)
for fraction, end_time, average_from in ((0.6, 0.02, 0.01), (1.5, 0.3, 0.1)):
    sim = Simulation(case_with(gas={"inlet_velocity": fraction * u_star}, **options), particles=settled)
    assert sim.ranks.size == comm.Get_size() and sim.particles.count < count
    sim.run(end_time=end_time, progress=False)
    d = sim.coupling_diagnostics
    dp = d["pressure_drop"][d["time"] > average_from].mean()
    if comm.Get_rank() == 0:
        reference = fixed_bed_pressure_drop(fraction * u_star, eps_bed, count, case) if fraction < 1 else weight
        print(f"U = {fraction} U*: pressure drop / expected = {dp / reference:.4f}")
print(f"ok {comm.Get_rank()}")
