"""Gas phase: the volume-filtered, constant-density low-Mach Navier-Stokes solver (paper Eqs. 1-4).

Axis convention: index 0 is x, the vertical and streamwise direction (gravity along -x, gas
entering at x = lo); 1 and 2 are lateral. Arrays are numpy views of the core's storage (no copy):

* cell fields (``volume_fraction``, ``volume_fraction_next``, ``pressure``,
  ``continuity_residual``) have shape ``cells``; cell (i, j, k) is centred at
  ``lo + (i + 1/2, j + 1/2, k + 1/2) * spacing``;
* face fields of component c (``superficial_velocity[c]``, ``velocity[c]``,
  ``interphase_force[c]``) have shape ``cells`` with one more entry along c when c is bounded;
  entry i along c is the face at ``lo_c + i * spacing_c``, the other indices are cell centres.

The state is the superficial velocity U = eps_f u_f, the variable that is projected: with
constant density the pressure equation is then a constant-coefficient Poisson equation (see
docs/gas.md). To couple particles, write eps_f^{n+1} into ``volume_fraction_next`` and the
interphase force F_inter [N/m^3] (subtracted in Eq. 2) into ``interphase_force`` before ``step``.
"""
from __future__ import annotations

import logging
from typing import Sequence

import numpy as np

from fluidbed import _core

__all__ = ["GasSolver", "PoissonSolver", "BOUNDARY_KINDS", "PRESSURE_SOLVERS"]

log = logging.getLogger(__name__)

BOUNDARY_KINDS = ("periodic", "inflow", "outflow", "slip_wall", "noslip_wall")
PRESSURE_SOLVERS = ("auto", "multigrid", "fft", "hypre")
PoissonSolver = _core.PoissonSolver


def _three(name: str, value, kind=float) -> list:
    values = list(value)
    if len(values) != 3:
        raise ValueError(f"{name} must have 3 entries (x, y, z), got {value!r}")
    return [kind(v) for v in values]


class GasSolver:
    """Staggered-grid gas solver with a pressure projection on eps_f u_f.

    Parameters
    ----------
    cells: cells along x, y, z (z = 1 for a 2-D case).
    length: box edge lengths [m]; lo: lower corner [m].
    boundary_lo, boundary_hi: per direction, one of ``BOUNDARY_KINDS``; ``inflow`` only at x lo,
        ``outflow`` only at x hi, ``periodic`` on both sides or neither.
    density, viscosity: rho_f [kg/m^3], mu [Pa s]; the defaults are Table 1's, as in the case
        schema. gravity: [m/s^2].
    inflow_velocity: superficial velocity eps_f u_f through the inflow face [m/s].
    sub_iterations: Crank-Nicolson sub-iterations per step (>= 2 for second order in time).
    implicit_viscous: approximate Jacobian of the sub-iterations: the factorised viscous operator
        (semi-implicit, no viscous time-step limit) if True, the identity (explicit) if False.
    pressure_solver: ``auto`` (on one rank FFT when y and z are periodic and x bounded, else
        multigrid; hypre on several), ``multigrid``, ``fft`` or ``hypre`` (needs a decomposition).
        pressure_tolerance: relative residual of each pressure solve.
    decomposition, comm: this rank's block of a decomposed grid (a ``_core.Decomposition`` of
        ``cells`` and an mpi4py communicator; docs/parallel.md). Every field then has the block's
        shape ``block_cells`` and starts at global cell ``block_first_cell``; ``step`` and the
        constructor are collective. Without them the solver holds the whole grid.
    """

    def __init__(
        self,
        cells: Sequence[int],
        length: Sequence[float],
        lo: Sequence[float] = (0.0, 0.0, 0.0),
        boundary_lo: Sequence[str] = ("inflow", "periodic", "periodic"),
        boundary_hi: Sequence[str] = ("outflow", "periodic", "periodic"),
        density: float = 1.13,
        viscosity: float = 1.77e-5,
        gravity: Sequence[float] = (-9.81, 0.0, 0.0),
        inflow_velocity: float = 0.0,
        sub_iterations: int = 2,
        pressure_solver: str = "auto",
        pressure_tolerance: float = 1e-10,
        pressure_max_iterations: int = 200,
        implicit_viscous: bool = True,
        decomposition=None,
        comm=None,
    ):
        cells = _three("cells", cells, int)
        for key, kinds in (("boundary_lo", boundary_lo), ("boundary_hi", boundary_hi)):
            for k in kinds:
                if k not in BOUNDARY_KINDS:
                    raise ValueError(f"{key}: {k!r} is not one of {BOUNDARY_KINDS}")
        if pressure_solver not in PRESSURE_SOLVERS:
            raise ValueError(f"pressure_solver: {pressure_solver!r} is not one of {PRESSURE_SOLVERS}")
        self._core = _core.GasSolver(
            cells, _three("lo", lo), _three("length", length), list(boundary_lo),
            list(boundary_hi), float(density), float(viscosity), _three("gravity", gravity),
            float(inflow_velocity), int(sub_iterations), pressure_solver,
            float(pressure_tolerance), int(pressure_max_iterations), bool(implicit_viscous),
            decomposition, comm.py2f() if comm is not None else 0,
        )
        self.cells = tuple(cells)
        self.decomposition = decomposition
        self.block_cells = tuple(self._core.cells)
        self.block_first_cell = tuple(self._core.block_first_cell)
        self.lo = np.array(_three("lo", lo))
        self.length = np.array(_three("length", length))
        self.spacing = self.length / np.array(cells)
        self.boundary_lo = tuple(boundary_lo)
        self.boundary_hi = tuple(boundary_hi)
        self.density = float(density)
        self.viscosity = float(viscosity)
        # views alias the core's storage; keep them so every access returns the same arrays
        self.volume_fraction = self._core.volume_fraction
        self.volume_fraction_next = self._core.volume_fraction_next
        self.pressure = self._core.pressure
        self.continuity_residual = self._core.continuity_residual
        self.superficial_velocity = tuple(self._core.superficial_velocity(c) for c in range(3))
        self.velocity = tuple(self._core.velocity(c) for c in range(3))
        self.interphase_force = tuple(self._core.interphase_force(c) for c in range(3))
        # implicit part of the exchange: the gas feels interphase_force + K u (K: drag coefficients)
        self.interphase_coefficient = tuple(self._core.interphase_coefficient(c) for c in range(3))
        self._stress_divergence = tuple(self._core.stress_divergence(c) for c in range(3))
        log.info("gas solver: %s cells%s, pressure solver %s", self.cells,
                 f" (this block {self.block_cells} from {self.block_first_cell})" if decomposition else "",
                 self.pressure_solver)

    # --- time advancement -------------------------------------------------------------------
    def step(self, dt: float) -> None:
        """One step from ``volume_fraction`` (eps^n) to ``volume_fraction_next`` (eps^{n+1})."""
        self._core.step(float(dt))
        if log.isEnabledFor(logging.DEBUG):
            log.debug("gas step %d: %s %s", self.step_count, self.pressure_solver,
                      [r["iterations"] for r in self.last_pressure_reports])

    def advance(self, dt: float, steps: int) -> None:
        """``steps`` steps of size dt with ``volume_fraction_next`` held fixed."""
        self._core.advance(float(dt), int(steps))
        log.debug("gas advanced to step %d: %s %s", self.step_count, self.pressure_solver,
                  self.last_pressure_reports)

    def refresh(self) -> None:
        """Recompute interstitial velocity and ghosts after editing the state arrays in place."""
        self._core.refresh()

    # --- state and diagnostics --------------------------------------------------------------
    @property
    def time(self) -> float:
        return self._core.time

    @time.setter
    def time(self, value: float) -> None:
        self._core.time = float(value)

    @property
    def step_count(self) -> int:
        return self._core.step_count

    @property
    def pressure_solver(self) -> str:
        return self._core.pressure_solver

    @property
    def last_pressure_reports(self) -> list[dict]:
        """Iterations and relative residual of each pressure solve of the last step."""
        return self._core.last_pressure_reports

    @property
    def inflow_rate(self) -> float:
        """Volumetric gas flow through the inflow face in the last step [m^3/s]."""
        return self._core.inflow_rate

    @property
    def outflow_rate(self) -> float:
        """Volumetric gas flow through the outflow face in the last step [m^3/s]."""
        return self._core.outflow_rate

    @property
    def storage_rate(self) -> float:
        """d/dt of the gas volume in the box over the last step [m^3/s]."""
        return self._core.storage_rate

    def stress_divergence(self) -> tuple:
        """div(tau) = -grad p + div(sigma) on the faces [N/m^3] from the current state (views,
        refreshed by this call; zero on boundary faces): the V_p div(tau) term of Eq. 10."""
        self._core.compute_stress_divergence()
        return self._stress_divergence

    def cell_velocity(self) -> np.ndarray:
        """Interstitial gas velocity at cell centres, shape cells + (3,) (a copy)."""
        return self._core.cell_velocity()

    def cell_centres(self, direction: int) -> np.ndarray:
        """Coordinates of the (block's) cell centres along a direction [m]."""
        d = int(direction)
        first = self.block_first_cell[d]
        return self.lo[d] + (first + np.arange(self.block_cells[d]) + 0.5) * self.spacing[d]

    def face_positions(self, component: int) -> np.ndarray:
        """Coordinates along ``component`` of the (block's) faces normal to it, as stored [m]."""
        c = int(component)
        n = self.superficial_velocity[c].shape[c]
        return self.lo[c] + (self.block_first_cell[c] + np.arange(n)) * self.spacing[c]
