// The gas step held below a convective CFL limit (time.gas_cfl_limit): the gas step is
// `substeps` particle steps, and its explicit convection is stable only while the gas crosses
// less than about one cell per step. A bed lifted as a plug drives the gas in the gap below it
// many times faster than U_in (docs/gas.md), so after each gas step whose CFL c exceeded the
// limit, the particle steps per gas step are cut to n * limit / c (at least 1); they are given
// back one at a time, up to the case's value, once the CFL with one more has stayed below
// `recovery` of the limit for `calm_gas_steps` gas steps. The particle step itself never
// changes, so the collisions stay resolved as the case set them. The decisions follow from the
// gas CFL (a reduction over all ranks) alone, and their state (`calm`) is kept in checkpoints,
// so runs stay reproducible and restarts bit for bit.
#pragma once

namespace fluidbed {

struct GasStepControl {
  static constexpr int calm_gas_steps = 20;
  static constexpr double recovery = 0.7;

  int nominal = 1;     // the case's particle_substeps
  double limit = 0.0;  // 0: the gas step is fixed
  int calm = 0;        // gas steps in a row calm enough to give one substep back

  // The particle steps for the next gas step, from the gas CFL of the one just taken.
  int after_gas_step(double cfl, int substeps) {
    if (limit <= 0.0 || !(cfl == cfl)) return substeps;
    if (cfl > limit && substeps > 1) {
      calm = 0;
      const int cut = static_cast<int>(substeps * limit / cfl);
      return cut > 1 ? cut : 1;
    }
    if (substeps >= nominal) {
      calm = 0;
      return substeps;
    }
    calm = cfl * (substeps + 1) / substeps < recovery * limit ? calm + 1 : 0;
    if (calm >= calm_gas_steps) {
      calm = 0;
      return substeps + 1;
    }
    return substeps;
  }
};

}  // namespace fluidbed
