"""The gas step held below a convective CFL limit (`time.gas_cfl_limit`): the gas step is
particle_substeps particle steps, and its explicit convection is stable only while the gas
crosses less than about one cell per step. A bed lifted as a plug drives the gas in the gap
below it many times faster than U_in (docs/gas.md), so after each gas step whose CFL c exceeded
the limit, the particle steps per gas step are cut to n * limit / c (at least 1); they are
given back one at a time, up to the case's value, once the CFL with one more has stayed below
RECOVERY of the limit for CALM_GAS_STEPS gas steps. The particle step itself never changes, so
the collisions stay resolved as the case set them. The decisions follow from the gas CFL (a
reduction over all ranks) alone, and their state is kept in checkpoints, so runs stay
reproducible and restarts bit for bit."""

from __future__ import annotations

CALM_GAS_STEPS = 20
RECOVERY = 0.7


class GasStepControl:
    def __init__(self, nominal: int, limit: float):
        self.nominal = int(nominal)  # the case's particle_substeps
        self.limit = float(limit)    # 0: the gas step is fixed
        self.calm = 0                # gas steps in a row calm enough to give one substep back

    def after_gas_step(self, cfl: float, substeps: int) -> int:
        """The particle steps for the next gas step, from the gas CFL of the one just taken."""
        if self.limit <= 0.0 or not cfl == cfl:
            return substeps
        if cfl > self.limit and substeps > 1:
            self.calm = 0
            return max(1, int(substeps * self.limit / cfl))
        if substeps >= self.nominal:
            self.calm = 0
            return substeps
        self.calm = self.calm + 1 if cfl * (substeps + 1) / substeps < RECOVERY * self.limit else 0
        if self.calm >= CALM_GAS_STEPS:
            self.calm = 0
            return substeps + 1
        return substeps
