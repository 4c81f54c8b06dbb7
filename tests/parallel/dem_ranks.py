"""Run under mpirun by test_dem_ranks.py: a shaken particle bed (no gas) advanced on the ranks
of a decomposition; rank 0 saves every particle's state, ordered by id, to the given file.

    dem_ranks.py CASE INTEGRATOR STEPS BLOCKS OUT [KEY=VALUE ...]   (BLOCKS: pxXpyXpz or 'auto')"""

import sys

import numpy as np

from fluidbed import Case, _core
from fluidbed.simulation.initial import initial_particles
from fluidbed.simulation.simulation import _make_core


def shaken_bed(case_name: str, integrator: str, overrides=()):
    """The case's lattice with random velocities (0.3 m/s): particles cross every seam within a
    few hundred steps, and collide across them."""
    case = Case.load(case_name, [f"time.integrator='{integrator}'", "gas.enabled=false", *overrides])
    init = initial_particles(case)
    rng = np.random.default_rng(7)
    init["velocity"] = rng.normal(0.0, 0.3, init["position"].shape)
    if case.dimension == 2:
        init["velocity"][:, 2] = 0.0
    init["id"] = np.arange(len(init["position"]), dtype=np.int64)
    return case, init


def owned_state(core) -> dict:
    own = core.ghost == 0
    names = ("id", "position", "velocity", *(("angular_velocity", "torque") if core.frictional else ()))
    return {name: np.array(getattr(core, name))[own] for name in names}


def main():
    from mpi4py import MPI

    comm = MPI.COMM_WORLD
    case_name, integrator, steps, blocks, out = sys.argv[1:6]
    case, init = shaken_bed(case_name, integrator, sys.argv[6:])
    if blocks == "auto":
        dec = _core.choose_decomposition(case.cells, case.periodic, comm.Get_size())
    else:
        dec = _core.Decomposition(case.cells, [int(b) for b in blocks.split("x")], case.periodic)
    owner = _core.particle_owners(dec, [0.0, 0.0, 0.0], case.box_length, case.periodic, init["position"])
    mine = {k: v[owner == comm.Get_rank()] for k, v in init.items()}
    core = _make_core(case, mine, decomposition=dec, comm=comm.py2f())
    core.advance(int(steps))
    kinetic = core.step_diagnostics()["kinetic_energy"]
    parts = comm.gather(owned_state(core), root=0)
    if comm.Get_rank() == 0:
        state = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
        order = np.argsort(state["id"])
        np.savez(out, kinetic_energy=kinetic, **{k: v[order] for k, v in state.items()})


if __name__ == "__main__":
    main()
