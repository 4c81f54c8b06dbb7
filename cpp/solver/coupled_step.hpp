// The coupled time step of the Euler-Lagrange method (§3.3): one gas step of size
// substeps * dt_p that composes the particle solver, the gas solver and the exchange between
// them. The coupling is first order in time, as in the paper:
//   1. the gas stress divergence and velocity are sampled at the particles (Eq. 10);
//   2. the particles take `substeps` steps with collisions, gravity and the gas force;
//   3. the solid volume (eps_f^{n+1}, Eqs. 18-19), the drag coefficients and the explicit part
//      of the interphase force (Eq. 7, averaged over the substeps) are mollified in one pass
//      and moved to the gas solver's faces;
//   4. the gas takes its step from eps_f^n to eps_f^{n+1}.
#pragma once
#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include "coupling/block_mollifier.hpp"
#include "coupling/drag.hpp"
#include "coupling/mollifier.hpp"
#include "gas/gas_solver.hpp"
#include "particles/dem_solver.hpp"
#include "solver/coupled_record.hpp"
#include "solver/gas_step_control.hpp"

namespace fluidbed {

struct CoupledSettings {
  int substeps = 5;               // particle steps per gas step
  DragModel drag;
  bool frozen_drag = false;       // beta evaluated once per gas step
  bool two_way = true;            // false: the gas never feels the particles (eps_f = 1)
  double volume_fraction_floor = 0.0;  // eps_f is bounded below by it (counted in floor_hits)
  // A bed of several sizes: the drag sees each particle's diameter relative to the local Sauter
  // mean (coupling/drag.hpp), mollified with the solid volume in the same pass.
  bool polydisperse = false;
  double bed_height_fraction = 0.99;  // the bed height of the records (analysis/bed_height.py)
  double gas_cfl_limit = 0.0;         // time.gas_cfl_limit: 0 keeps the gas step fixed
  // gas.inlet_ramp_time: the inflow rises linearly from 0 to the gas's own inflow velocity
  // (GasSettings::inflow_velocity, U_in) over it (0: none).
  double inlet_ramp_time = 0.0;
  // The inflow's superficial velocity at time t, towards U_in = `target`.
  double inflow_at(double t, double target) const {
    return inlet_ramp_time > 0.0 && t < inlet_ramp_time ? target * t / inlet_ramp_time : target;
  }
};

class CoupledStep {
 public:
  // mollifier: over the gas's whole grid; on a block of several (the gas's block(), the
  // particles decomposed alike) the step mollifies over the block and folds across its seams
  // (coupling/block_mollifier.hpp). Collective then.
  CoupledStep(GasSolver& gas, DemSolver& particles, const Mollifier& mollifier, const CoupledSettings& settings);

  // append: keep the particles' step records of the gas steps before (advance's chunk).
  void step(bool append = false);
  // Whole gas steps until at least particle_steps particle steps are done, or a step fails
  // (health()): after each, its record is kept (records()) and the gas-step control picks
  // the next one's substeps. Collective on several blocks.
  void advance(std::int64_t particle_steps);
  // The record of the current state (the gas step's fields as they are now), without stepping;
  // substeps and next_substeps are the current substeps. Collective.
  CoupledRecord measure();
  // The records of the gas steps advanced since the last call, copied out; the store keeps its
  // capacity, so that the next chunk's steps do not allocate.
  std::vector<CoupledRecord> take_records() {
    std::vector<CoupledRecord> out(records_);
    records_.clear();
    return out;
  }
  // Particle steps per gas step: the gas step is substeps * dt_p, which the control changes
  // between gas steps (gas_step_control.hpp); nominal() is the case's value.
  int substeps() const { return settings_.substeps; }
  void set_substeps(int substeps);
  GasStepControl& gas_step_control() { return control_; }
  // eps_f = 1 - mollified solid volume (volume[i] of storage row i; ghost rows ignored) on the
  // block's cells (k fastest),
  // bounded below by the floor (cells raised are counted in floor_hits): the gas fraction a
  // run starts from. Collective on several blocks.
  std::vector<double> gas_fraction(const double* volume);
  index_t particle_rows() const { return particles_.particles().count; }  // own and ghost rows
  index_t block_cells() const { return gas_.layout().interior_count(); }

  // Diagnostics of the last step: sums over all ranks' particles of the substep-averaged
  // interphase force f_inter [N], of its explicit part S_p [N] and of the drag coefficients beta
  // [kg/s]; floor_hits counts this rank's cells.
  std::array<double, 3> exchange_total{}, explicit_total{};
  double coefficient_total = 0.0;
  std::int64_t floor_hits = 0;              // cells raised to the floor, all steps so far
  std::array<double, 5> seconds{};          // interpolation, particles, mollification, gas, records
  // The first failed step (core/health.hpp): the particles' own check, or the gas's. A failed
  // step leaves the gas at its last good state and later calls do nothing.
  const Health& health() const { return particles_.health().ok() ? gas_health_ : particles_.health(); }

 private:
  void exchange_to_gas();
  // Bound eps_f below by the floor, counting the cells that needed it.
  void bound_volume_fraction(std::vector<double>& eps);
  void to_ghosted(const double* cells, Field& ghosted);
  // The ghosted solid volume and surface moment of a polydisperse bed, from their cell fields.
  void keep_sauter_fields(const double* volume, const double* surface);
  // Both mollified afresh from the particles' current positions (a run's first step, or each step
  // of one-way coupling, where the exchange mollifies nothing).
  void refresh_sauter_fields();
  void ghosted_to_faces(Field& faces, int component) const;
  void check_gas();
  double pressure_drop() const;
  // Mean eps_f over the cells whose centres lie below height (all ranks; NaN when none).
  double mean_volume_fraction_below(double height) const;
  // Gas kinetic energy and CFL from the cell-centred velocity.
  std::array<double, 2> gas_energy_and_cfl();

  GasSolver& gas_;
  DemSolver& particles_;
  BlockMollifier mollifier_;
  CoupledSettings settings_;
  double inlet_velocity_ = 0.0;  // U_in, the ramp's target: the gas's inflow when the step was built
  std::vector<double> quantity_, fields_, eps_;  // scratch: 5 x particles, 5 x cells, cells
  Field ghosted_;                                // a cell field with the block's ghost layer
  Field solid_volume_, solid_surface_;           // polydisperse: sum V_p and sum pi d^2 / 6 per volume
  bool sauter_current_ = false;                  // they hold the particles' current positions
  Health gas_health_;
  GasStepControl control_;
  std::vector<CoupledRecord> records_;
  std::vector<double> heights_, cell_velocity_;  // the records' workspace, kept between steps
};

}  // namespace fluidbed
