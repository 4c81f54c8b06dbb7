// What a coupled run records after every gas step (the rows of coupling.csv, docs/output.md),
// computed where the fields live, as reductions over all ranks: Python only collects the rows
// between chunks of gas steps.
#pragma once
#include <array>
#include <cstdint>

namespace fluidbed {

struct CoupledRecord {
  std::int64_t step = 0;          // particle steps so far
  double time = 0.0;              // [s]
  // Mean pressure of the bottom cell row minus the top row, less the gas's own hydrostatic head
  // rho_f g (L_x - dx) [Pa]: compare with the bed weight per area.
  double pressure_drop = 0.0;
  double solid_volume = 0.0;      // sum of V_p over the particles [m^3]
  double bed_height = 0.0;        // the height below which `bed_height_fraction` of them lie [m]
  double bed_volume_fraction = 0.0;  // mean eps_f of the cells whose centres lie below it
  double gas_kinetic_energy = 0.0;   // 1/2 rho_f sum_cells eps_f |u|^2 V_c, u cell-centred [J]
  double particle_kinetic_energy = 0.0;  // translational [J]
  std::array<double, 3> exchange{};  // sum over particles of f_inter, substep-averaged [N]
  std::int64_t floor_hits = 0;    // cells raised to the volume-fraction floor so far
  double gas_cfl = 0.0;           // max over cells and directions of |u_d| dt_gas / dx_d
  int substeps = 0;               // particle steps of this gas step
  int next_substeps = 0;          // of the next one (time.gas_cfl_limit, gas_step_control.hpp)
};

}  // namespace fluidbed
