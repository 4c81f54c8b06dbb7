"""Run under mpirun by test_run_ranks.py: a particle bed on 2 ranks whose rank 1 sees its clock
run 1,000 times faster, so that left to itself it would choose other chunks of steps per core call
than rank 0. The chunks must still agree (each call ends with a collective sum, which unlike
chunks would pair with another rank's per-step reduction): rank 0 compares every rank's
sequence of chunks. Prints 'ok <rank> <step>'."""

import time
from types import SimpleNamespace

from mpi4py import MPI

import fluidbed.simulation.simulation as simulation_module
from fluidbed import Case, Simulation

rank = MPI.COMM_WORLD.Get_rank()
if rank == 1:
    simulation_module.wallclock = SimpleNamespace(perf_counter=lambda: 1000.0 * time.perf_counter())
sim = Simulation(Case.load("demo-2d", ["gas.enabled=false", "numerics.threads=1"]))
chunks = []
advance = sim._advance
sim._advance = lambda steps: (chunks.append(steps), advance(steps))
sim.run(steps=3000, progress=False)
every = MPI.COMM_WORLD.gather(chunks, root=0)
if rank == 0:
    assert every[0] == every[1], every
    assert len(set(every[0])) > 2, every  # the chunks did adapt
print(f"ok {rank} {sim.step}", flush=True)
