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
The step runs in C++ (cpp/solver/coupled_step.hpp); this class builds it from the case and
gives the diagnostics.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _core
from ..gas import GasSolver


class TwoWayCoupling:
    def __init__(self, case, dem):
        g, t = case.gas, case.time
        self.case, self.dem = case, dem
        self.cells = tuple(case.cells)
        self.length = tuple(case.box_length)
        self.periodic = tuple(case.periodic)
        self.substeps = t.particle_substeps
        self.gas_time_step = t.particle_substeps * t.time_step
        lo = tuple("periodic" if p else k for p, k in zip(self.periodic, ("inflow", "slip_wall", "slip_wall")))
        hi = tuple("periodic" if p else k for p, k in zip(self.periodic, ("outflow", "slip_wall", "slip_wall")))
        self.gas = GasSolver(cells=self.cells, length=self.length, boundary_lo=lo, boundary_hi=hi,
                             density=g.density, viscosity=g.viscosity, gravity=(-case.physics.gravity, 0.0, 0.0),
                             inflow_velocity=g.inlet_velocity, sub_iterations=g.sub_iterations,
                             pressure_solver=g.pressure_solver)
        self.cell_volume = float(np.prod(np.array(self.length) / np.array(self.cells)))
        self.mollifier = _core.Mollifier(list(self.cells), [0.0, 0.0, 0.0], list(self.length), list(self.periodic),
                                         self.length[0] / self.cells[0])
        self.floor = g.volume_fraction_floor
        self.two_way = g.coupling == "two_way"
        self._start_floor_hits = 0
        dem.enable_fluid()
        eps = self.gas_fraction()
        self.gas.volume_fraction[...] = eps
        self.gas.volume_fraction_next[...] = eps
        self.gas.refresh()
        # the step itself runs in C++ (cpp/solver/coupled_step.hpp)
        self._step = _core.CoupledStep(self.gas._core, dem, self.mollifier, self.substeps, g.drag_law,
                                       g.drag_reynolds, g.density, g.viscosity, g.drag_update == "gas_step",
                                       self.two_way, self.floor)

    def particle_volumes(self) -> np.ndarray:
        return 4.0 / 3.0 * math.pi * np.asarray(self.dem.radius) ** 3

    def gas_fraction(self) -> np.ndarray:
        """eps_f = 1 - mollified solid volume per cell volume, bounded below by the floor
        (1 everywhere with one-way coupling)."""
        if not self.two_way:
            return np.ones(self.cells)
        solid = self.mollifier.scatter(np.asarray(self.dem.position), self.particle_volumes())
        return self._bounded(1.0 - solid)

    def _bounded(self, eps: np.ndarray) -> np.ndarray:
        below = eps < self.floor
        if below.any():
            self._start_floor_hits += int(below.sum())
            eps = np.maximum(eps, self.floor)
        return eps

    def step(self) -> None:
        """One gas step: sample the gas at the particles, take the particle substeps, mollify
        the exchange onto the gas grid, take the gas step (§3.3)."""
        self._step.step()

    @property
    def floor_hits(self) -> int:
        """Cells whose eps_f was raised to the volume-fraction floor, over the whole run."""
        return self._start_floor_hits + self._step.floor_hits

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

    # diagnostics --------------------------------------------------------------------------
    def pressure_drop(self) -> float:
        """Mean pressure of the bottom cell row minus the top row, less the gas's own hydrostatic
        head: compare with the bed weight per area, (rho_p - rho_f) g V_solid / A."""
        p = self.gas.pressure
        dx = self.length[0] / self.cells[0]
        head = self.case.gas.density * self.case.physics.gravity * (self.length[0] - dx)
        return float(p[0].mean() - p[-1].mean() - head)

    def gas_kinetic_energy(self) -> float:
        u = self.gas.cell_velocity()
        eps = self.gas.volume_fraction
        return float(0.5 * self.case.gas.density * np.sum(eps[..., None] * u**2) * self.cell_volume)

    def fields(self) -> dict:
        return {"volume_fraction": np.array(self.gas.volume_fraction), "velocity": self.gas.cell_velocity(),
                "pressure": np.array(self.gas.pressure)}

    def state(self) -> dict:
        gas = self.gas
        out = {"gas_volume_fraction": np.array(gas.volume_fraction), "gas_pressure": np.array(gas.pressure),
               "gas_time": gas.time, "gas_step_count": gas.step_count}
        for c in range(3):
            out[f"gas_superficial_velocity_{c}"] = np.array(gas.superficial_velocity[c])
        return out

    def load_state(self, state: dict) -> None:
        gas = self.gas
        gas.volume_fraction[...] = state["gas_volume_fraction"]
        gas.volume_fraction_next[...] = state["gas_volume_fraction"]
        gas.pressure[...] = state["gas_pressure"]
        for c in range(3):
            gas.superficial_velocity[c][...] = state[f"gas_superficial_velocity_{c}"]
        gas.refresh()
