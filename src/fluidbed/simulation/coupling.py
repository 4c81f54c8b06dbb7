"""Two-way coupling of the particles and the gas (paper §2.3, §3.2, §3.3).

One gas step of size particle_substeps * dt_p:
1. the gas velocity, eps_f and V_p div(tau) are interpolated to the particles (trilinear);
2. the particles advance particle_substeps steps with collisions, gravity and the gas force
   f_inter = V_p div(tau) + f_drag (Eqs. 6, 10-13), evaluated at every stage's velocity, each
   particle accumulating the force it received;
3. the solid volume and the step-averaged force are mollified onto the grid (Eqs. 17-19),
   giving eps_f^{n+1} and F_inter (Eq. 7), which the gas receives with the opposite sign;
4. the gas advances from eps_f^n to eps_f^{n+1}.
The coupling is first order in time, as in the paper: the gas is frozen during the substeps.
The step runs in C++ (cpp/solver/coupled_step.hpp), chunks of gas steps per call, each gas
step followed by its record (cpp/solver/coupled_record.hpp: pressure drop, bed height, energies,
exchange, gas CFL) and the gas-step control (cpp/solver/gas_step_control.hpp); this class builds
it from the case and hands the records over.
"""

from __future__ import annotations

import logging
import math

import numpy as np

from .. import _core
from ..analysis.bed_height import DEFAULT_FRACTION
from ..gas import GasSolver
from ..io.ranked_file import Share
from ..parallel.fields import block_from, gather_block
from ..parallel.ranks import Ranks

log = logging.getLogger(__name__)


# gas.wall: the gas solver's condition at the walled lateral sides (domain.periodic false)
WALL_KINDS = {"slip": "slip_wall", "no_slip": "noslip_wall"}


class TwoWayCoupling:
    def __init__(self, case, dem, decomposition=None, ranks: Ranks | None = None):
        g, t = case.gas, case.time
        self.case, self.dem = case, dem
        self.ranks = ranks if ranks is not None else Ranks()
        self.cells = tuple(case.cells)
        self.length = tuple(case.box_length)
        self.periodic = tuple(case.periodic)
        self.time_step = t.time_step
        wall = WALL_KINDS[g.wall]
        lo = tuple("periodic" if p else k for p, k in zip(self.periodic, ("inflow", wall, wall)))
        hi = tuple("periodic" if p else k for p, k in zip(self.periodic, ("outflow", wall, wall)))
        self.gas = GasSolver(cells=self.cells, length=self.length, boundary_lo=lo, boundary_hi=hi,
                             density=g.density, viscosity=g.viscosity, gravity=(-case.physics.gravity, 0.0, 0.0),
                             inflow_velocity=g.inlet_velocity, sub_iterations=g.sub_iterations,
                             pressure_solver=g.pressure_solver, decomposition=decomposition,
                             comm=self.ranks.comm if decomposition is not None else None)
        self.cell_volume = float(np.prod(np.array(self.length) / np.array(self.cells)))
        self.mollifier = _core.Mollifier(list(self.cells), [0.0, 0.0, 0.0], list(self.length), list(self.periodic),
                                         self.length[0] / self.cells[0], kernel=g.mollifier)
        log.info("coupling: %s, drag %s (beta %s), mollifier %s kernel, delta = %.3g m", g.coupling, g.drag_law,
                 "held over the gas step" if g.drag_update == "gas_step" else "at every particle stage",
                 g.mollifier, self.length[0] / self.cells[0])
        self.floor = g.volume_fraction_floor
        self.two_way = g.coupling == "two_way"
        dem.enable_fluid()
        self.polydisperse = self._sizes_vary(dem)
        # the step itself runs in C++ (cpp/solver/coupled_step.hpp)
        self._step = _core.CoupledStep(self.gas._core, dem, self.mollifier, t.particle_substeps, g.drag_law,
                                       g.drag_reynolds, g.density, g.viscosity, g.drag_update == "gas_step",
                                       self.two_way, self.floor, self.polydisperse, DEFAULT_FRACTION,
                                       t.gas_cfl_limit, g.inlet_ramp_time)
        eps = self.gas_fraction()
        self.gas.volume_fraction[...] = eps
        self.gas.volume_fraction_next[...] = eps
        self.gas.refresh()

    def _sizes_vary(self, dem) -> bool:
        """Whether the bed holds several sizes (on every rank together): the drag then takes its
        polydisperse form, each particle against the local Sauter mean (cpp/coupling/drag.hpp)."""
        radius = np.asarray(dem.radius)
        largest = float(radius.max()) if len(radius) else 0.0
        smallest = float(radius.min()) if len(radius) else math.inf
        largest, negated = self.ranks.maximum(largest), self.ranks.maximum(-smallest)
        return largest > -negated

    @property
    def substeps(self) -> int:
        """Particle steps per gas step now (time.particle_substeps, or fewer while the gas CFL
        is held below time.gas_cfl_limit: cpp/solver/gas_step_control.hpp)."""
        return self._step.substeps

    @property
    def gas_time_step(self) -> float:
        return self.substeps * self.time_step

    def particle_volumes(self) -> np.ndarray:
        return 4.0 / 3.0 * math.pi * np.asarray(self.dem.radius) ** 3

    def gas_fraction(self) -> np.ndarray:
        """eps_f = 1 - mollified solid volume per cell volume, bounded below by the floor
        (1 everywhere with one-way coupling)."""
        return self._step.gas_fraction(np.ascontiguousarray(self.particle_volumes()), list(self.gas.block_cells))

    def advance(self, particle_steps: int) -> None:
        """Whole gas steps until at least particle_steps particle steps are done (or a step
        fails: health): each samples the gas at the particles, takes the particle substeps,
        mollifies the exchange onto the gas grid and takes the gas step (§3.3), then records
        its diagnostics and lets the gas-step control choose the next one's substeps."""
        self._step.advance(int(particle_steps))

    def take_records(self) -> dict:
        """The records of the gas steps advanced since the last call (columns of lists, the
        names of coupling.csv but bed_weight, whose solid_volume they carry)."""
        return self._step.take_records()

    def measure(self) -> dict:
        """The record of the current state, one row (collective)."""
        return self._step.measure()

    @property
    def floor_hits(self) -> int:
        """Cells whose eps_f was raised to the volume-fraction floor, over the whole run."""
        return self._step.floor_hits

    @property
    def health(self) -> tuple:
        """(issue, step, value) of the core's check of the last steps (cpp/core/health.hpp)."""
        return self._step.health

    @property
    def exchange_total(self) -> np.ndarray:
        """Sum over particles of f_inter averaged over the last gas step's substeps [N]."""
        return np.array(self._step.exchange_total)

    @property
    def explicit_total(self) -> np.ndarray:
        return np.array(self._step.explicit_total)

    @property
    def coefficient_total(self) -> float:
        return self._step.coefficient_total

    @property
    def seconds(self) -> dict:
        """Wall time per part of the coupled step, summed since the last reset_seconds()."""
        return self._step.seconds

    def reset_seconds(self) -> None:
        self._step.reset_seconds()

    def fields(self) -> dict:
        """This rank's block of the cell-centred fields (the whole grid on one process)."""
        return {"volume_fraction": np.array(self.gas.volume_fraction), "velocity": self.gas.cell_velocity(),
                "pressure": np.array(self.gas.pressure)}

    def gathered_fields(self) -> dict | None:
        """The whole grid's cell-centred fields on rank 0 (None elsewhere; collective)."""
        first, cells = self.gas.block_first_cell, self.cells
        out = {}
        for name, block in self.fields().items():
            whole = gather_block(self.ranks, (*first, 0)[:block.ndim], block, (*cells, 3)[:block.ndim])
            out[name] = whole
        return out if self.ranks.root else None

    def state(self) -> dict | None:
        """The gas's restart state, the whole grid on rank 0 (None elsewhere; collective)."""
        gas = self.gas
        first = gas.block_first_cell
        out = {"gas_volume_fraction": gather_block(self.ranks, first, gas.volume_fraction, self.cells),
               "gas_pressure": gather_block(self.ranks, first, gas.pressure, self.cells),
               "gas_time": gas.time, "gas_step_count": gas.step_count, **self._step_scalars()}
        for c in range(3):
            out[f"gas_superficial_velocity_{c}"] = gather_block(self.ranks, first, gas.superficial_velocity[c],
                                                                self._face_shape(c))
        return out if self.ranks.root else None

    def state_blocks(self) -> tuple[dict, dict]:
        """The gas's restart state as this rank's blocks of the whole arrays (Share) and its
        scalars, for a checkpoint written by every rank at once."""
        gas = self.gas
        first = tuple(gas.block_first_cell)
        blocks = {"gas_volume_fraction": Share(np.asarray(gas.volume_fraction), first, tuple(self.cells)),
                  "gas_pressure": Share(np.asarray(gas.pressure), first, tuple(self.cells))}
        for c in range(3):
            blocks[f"gas_superficial_velocity_{c}"] = Share(np.asarray(gas.superficial_velocity[c]), first,
                                                            self._face_shape(c))
        return blocks, {"gas_time": gas.time, "gas_step_count": gas.step_count, **self._step_scalars()}

    def _step_scalars(self) -> dict:
        return {"gas_substeps": self.substeps, "gas_calm_steps": self._step.calm_steps}

    def _face_shape(self, c: int) -> tuple:
        shape = list(self.cells)
        if not self.periodic[c] and self.cells[c] > 1:
            shape[c] += 1
        return tuple(shape)

    def load_state(self, state: dict) -> None:
        """The gas's state from a checkpoint's whole-grid arrays (each rank takes its block)."""
        gas = self.gas
        first = gas.block_first_cell

        def mine(key, like):
            return block_from(state[key], first, like.shape)

        # the gas step as the checkpoint left it (older checkpoints: the case's), within what the
        # restart's case allows: never above its particle_substeps, and fixed at them without
        # the CFL control
        nominal, limit = self.case.time.particle_substeps, self.case.time.gas_cfl_limit
        restored = min(int(state.get("gas_substeps", nominal)), nominal)
        self._step.substeps = restored if limit > 0 else nominal
        self._step.calm_steps = int(state.get("gas_calm_steps", 0)) if limit > 0 else 0
        gas.volume_fraction[...] = mine("gas_volume_fraction", gas.volume_fraction)
        gas.volume_fraction_next[...] = gas.volume_fraction
        gas.pressure[...] = mine("gas_pressure", gas.pressure)
        for c in range(3):
            gas.superficial_velocity[c][...] = mine(f"gas_superficial_velocity_{c}", gas.superficial_velocity[c])
        gas.refresh()
