"""Run under mpirun by test_gas_ranks.py: the gas solver (cpp/gas/gas_solver.hpp) on a block of
a decomposed grid, each rank holding its block (core/rank_block.hpp). Rank 0 gathers the fields
and checks them against the same flow solved by one process on the whole grid, and the flows
against their exact properties. Each rank prints 'ok <rank>' (an AssertionError otherwise).

    gas_ranks.py CASE BLOCKS [SOLVER [N]]   BLOCKS like 1x2x1, or 'auto'; SOLVER: the pressure
                                          solver on the ranks (hypre, fft or auto; default hypre);
                                          N: Taylor-Green's cells along x
"""

import sys

import numpy as np
from mpi4py import MPI

from fluidbed import _core
from fluidbed.gas import GasSolver

SOLVER = sys.argv[3] if len(sys.argv) > 3 else "hypre"
TAYLOR_GREEN_CELLS = int(sys.argv[4]) if len(sys.argv) > 4 else 32
comm = MPI.COMM_WORLD
rank, size = comm.Get_rank(), comm.Get_size()


def abort_all(kind, value, trace):
    """A failed check on one rank must not leave the others waiting in a collective."""
    sys.__excepthook__(kind, value, trace)
    sys.stderr.flush()
    comm.Abort(1)


sys.excepthook = abort_all

P = ("periodic",) * 3
# name: cells, length, boundary_lo, boundary_hi, viscosity, inflow velocity, gravity
CASES = {
    # fully periodic 2-D Taylor-Green vortex (below)
    "taylor-green": ((TAYLOR_GREEN_CELLS, TAYLOR_GREEN_CELLS, 1), (2 * np.pi, 2 * np.pi, 0.2), P, P,
                     0.1, 0.0, (0, 0, 0)),
    # the fluidized-bed layout: inflow at x lo, outflow at x hi, periodic y (and z)
    "column": ((32, 12, 1), (1.0, 0.375, 1 / 32), ("inflow", "periodic", "periodic"),
               ("outflow", "periodic", "periodic"), 1.8e-3, 0.4, (-9.81, 0, 0)),
    "column-3d": ((16, 12, 8), (1.0, 0.75, 0.5), ("inflow", "periodic", "periodic"),
                  ("outflow", "periodic", "periodic"), 1.8e-3, 0.4, (-9.81, 0, 0)),
    # a duct between no-slip walls along y: walls on a cut direction
    "duct": ((16, 12, 6), (1.0, 0.75, 0.5), ("inflow", "noslip_wall", "periodic"),
             ("outflow", "noslip_wall", "periodic"), 1.8e-2, 0.3, (-9.81, 0, 0)),
}


def blocks_of(text, cells, periodic):
    if text == "auto":
        return _core.choose_decomposition(list(cells), list(periodic), size)
    return _core.Decomposition(list(cells), [int(b) for b in text.split("x")], list(periodic))


def build(case, decomposition=None, comm_=None):
    cells, length, lo, hi, nu, U_in, g = CASES[case]
    return GasSolver(cells, length, boundary_lo=lo, boundary_hi=hi, density=1.2, viscosity=nu,
                     gravity=g, inflow_velocity=U_in, pressure_tolerance=1e-12,
                     pressure_solver=SOLVER if decomposition is not None else "auto",
                     pressure_max_iterations=400, decomposition=decomposition, comm=comm_)


def initial_state(gas, case):
    """The same flow on any block: a smooth field of the global face coordinates."""
    if case == "taylor-green":
        xf, xc = gas.face_positions(0), gas.cell_centres(1)
        yf, yc = gas.face_positions(1), gas.cell_centres(0)
        gas.superficial_velocity[0][:, :, 0] = np.sin(xf)[:, None] * np.cos(xc)[None, :]
        gas.superficial_velocity[1][:, :, 0] = -np.cos(yc)[:, None] * np.sin(yf)[None, :]
    else:
        for c in (1, 2):
            if gas.cells[c] == 1:
                continue
            V = gas.superficial_velocity[c]
            x, y = gas.cell_centres(0), gas.face_positions(c) if c == 1 else gas.cell_centres(1)
            z = gas.cell_centres(2) if c == 1 else gas.face_positions(2)
            X, Y, Z = np.meshgrid(x, y, z, indexing="ij")
            V[:] = 0.05 * np.sin(3 * X + 1) * np.cos(2 * np.pi * Y / gas.length[1] + 0.3) * np.cos(Z + 0.2)
        if gas.boundary_lo[1] == "noslip_wall":
            gas.superficial_velocity[1][:, [0, -1] if gas.block_cells[1] == gas.cells[1] else [], :] = 0
        # a gas fraction that varies, as a bed's does
        X, Y, Z = np.meshgrid(gas.cell_centres(0), gas.cell_centres(1), gas.cell_centres(2), indexing="ij")
        gas.volume_fraction[:] = 0.7 + 0.2 * np.sin(4 * X) * np.cos(2 * np.pi * Y / gas.length[1])
        gas.volume_fraction_next[:] = gas.volume_fraction + 0.01 * np.cos(3 * X)
    gas.refresh()


def gathered(gas, array, component=None):
    """The whole-grid array on rank 0 from every block's (faces: the block's own faces)."""
    first = gas.block_first_cell
    parts = comm.gather((first, np.array(array)), root=0)
    if rank != 0:
        return None
    shape = list(gas.cells)
    if component is not None and gas.boundary_lo[component] != "periodic":
        shape[component] += 1
    whole = np.full(shape, np.nan)
    for f, part in parts:
        whole[f[0]:f[0] + part.shape[0], f[1]:f[1] + part.shape[1], f[2]:f[2] + part.shape[2]] = part
    assert not np.isnan(whole).any(), "the blocks do not tile the grid"
    return whole


def state(gas):
    fields = {f"U{c}": gathered(gas, gas.superficial_velocity[c], c) for c in range(3)}
    fields["p"] = gathered(gas, gas.pressure)
    return fields


case, blocks = sys.argv[1], sys.argv[2]
if case == "errors":  # the refusals, alike on every rank
    cells, length, lo, hi = CASES["column"][:4]
    decomposition = blocks_of(blocks, cells, [b == "periodic" for b in lo])
    for solver in ("multigrid",):
        try:
            GasSolver(cells, length, pressure_solver=solver, decomposition=decomposition, comm=comm)
        except ValueError as error:
            if rank == 0:  # every rank refuses alike; one line, not lines interleaved
                print(f"refused: {error}", flush=True)
        else:
            raise AssertionError(f"pressure_solver {solver} accepted on {size} ranks")
    print(f"ok {rank}")
    sys.exit(0)
cells, length, lo, hi = CASES[case][:4]
periodic = [b == "periodic" for b in lo]
decomposition = blocks_of(blocks, cells, periodic)
gas = build(case, decomposition, comm)
expected = {"hypre": "hypre", "fft": "fft across ranks"}.get(SOLVER)
assert expected is None or gas.pressure_solver.startswith(expected), gas.pressure_solver
initial_state(gas, case)
dt, steps = (0.005, 40) if case == "taylor-green" else (2e-3, 10)
column_area = length[1] * length[2]
for _ in range(steps):
    gas.step(dt)
    if gas.inflow_rate > 0:  # every rank holds the global rates (reductions)
        expected = gas.inflow_rate - gas.storage_rate
        assert abs(gas.outflow_rate - expected) <= 1e-12 * gas.inflow_rate, (gas.outflow_rate, expected)
    residual = comm.allreduce(np.abs(gas.continuity_residual).max(), op=MPI.MAX)
    assert residual < 1e-8, residual
many = state(gas)

if rank == 0:
    one = build(case)
    initial_state(one, case)
    for _ in range(steps):
        one.step(dt)
    ones = {f"U{c}": np.array(one.superficial_velocity[c]) for c in range(3)}
    ones["p"] = np.array(one.pressure)
    for key, reference in ones.items():
        scale = max(np.abs(reference).max(), 1e-300)
        difference = np.abs(many[key] - reference).max() / scale
        print(f"{case} {blocks} {key}: {difference:.2e} relative to the one-process {one.pressure_solver}")
        assert difference < 1e-10, (key, difference)
    if case == "taylor-green":
        F = np.exp(-2 * (0.1 / 1.2) * gas.time)  # nu = mu / rho
        xf, xc = one.face_positions(0), one.cell_centres(1)
        exact = np.sin(xf)[:, None] * np.cos(xc)[None, :] * F
        print(f"taylor-green error {np.abs(many['U0'][:, :, 0] - exact).max():.3e}")
print(f"ok {rank}")
