// Structure-of-arrays particle data. Vector quantities are stored component-major in one
// buffer of 3 * capacity doubles (x components, then y, then z), so a kernel reads each
// component contiguously and Python sees an (n, 3) array through strides, without a copy.
#pragma once
#include <cstdint>
#include <vector>

#include "core/parallel.hpp"

namespace fluidbed {

// Plain pointers into the store: what a kernel is allowed to touch (design §3).
struct ParticleView {
  index_t count;
  index_t stride;  // capacity: offset between components of a vector quantity
  double* position;
  double* velocity;
  double* force;
  double* position_stage;  // integrator scratch: RK2 midpoint (null for Verlet)
  double* velocity_stage;  // RK2 midpoint / Verlet half step
  const double* radius;
  const double* inverse_mass;
  const std::uint8_t* ghost;  // 1 for a ghost row (particle_exchange.hpp); null on one rank
  // With rotation (frictional contacts), else null: angular velocity [rad/s], its integrator
  // stage, torque [N m], and each wall side's tangential spring (wall_springs components).
  double* angular_velocity = nullptr;
  double* angular_velocity_stage = nullptr;
  double* torque = nullptr;
  double* wall_shear = nullptr;
  double* wall_shear_stage = nullptr;
  std::uint8_t* wall_contacts = nullptr;  // bit 2 d + side: touching that wall at the last evaluation
  double* wall_roll = nullptr;            // with rolling resistance: each wall side's rolling spring
  double* wall_roll_stage = nullptr;
  FLUIDBED_INLINE bool owned(index_t i) const { return ghost == nullptr || ghost[i] == 0; }
};

// What a particle sees of the gas, sampled once per gas step (empty without a gas phase).
struct FluidSamples {
  std::vector<double> velocity;        // interstitial u_f at the particle (3 components)
  std::vector<double> volume_fraction; // eps_f at the particle
  std::vector<double> stress_force;    // V_p div(tau) [N] (Eq. 10), 3 components
  std::vector<double> exchange_force;  // sum over steps of f_inter = V_p div(tau) + f_drag [N]
  std::vector<double> drag_coefficient;      // sum over steps of beta [kg/s] (f_drag = beta (u_f - u_p))
  std::vector<double> drag_coefficient_now;  // beta of the latest force evaluation
  // A bed of several sizes: the local Sauter mean diameter <d> at the particle (polydisperse drag,
  // coupling/drag.hpp), sampled with the gas; empty otherwise.
  bool polydisperse = false;
  std::vector<double> mean_diameter;
};

// What a permutation may leave in place: arrays that are dead at that moment (overwritten
// before they are next read), arrays that are zero everywhere, and arrays with one value for
// every particle. A dead three-component array also serves as the permutation's scratch.
struct PermuteSkip {
  bool velocity_dead = false;
  bool stages_dead = false;  // position_stage and velocity_stage
  bool force_dead_or_zero = false;
  bool radius_uniform = false;
  bool inverse_mass_uniform = false;
};

// The tangential springs of a particle against the walls: 3 components for each of the six
// sides (side 2 d + 0 at the low end of direction d, 2 d + 1 at the high end).
inline constexpr int wall_sides = 6;
inline constexpr int wall_springs = 3 * wall_sides;

struct ParticleStore {
  index_t count = 0;
  std::vector<double> position, velocity, force, position_stage, velocity_stage;
  std::vector<double> radius, inverse_mass;
  std::vector<std::int64_t> id;  // stable identity; storage order changes when sorted
  std::vector<std::uint8_t> ghost;  // 1: a ghost copy of another rank's particle (empty on one rank)
  // Several ranks: each particle's place in the common storage order (ascending key; set at
  // every sort from the bin and the id, or from a checkpoint's row), empty on one rank.
  std::vector<std::int64_t> order_key;
  // Rotation (with frictional contacts only): component-major like velocity; wall_shear has
  // wall_springs components.
  std::vector<double> angular_velocity, angular_velocity_stage, torque, wall_shear, wall_shear_stage;
  std::vector<std::uint8_t> wall_contacts;  // which walls each particle touched at the last evaluation
  std::vector<double> wall_roll, wall_roll_stage;  // rolling resistance: wall_springs components
  FluidSamples fluid;
  // Which optional arrays exist (a store of no particles has them empty either way).
  bool position_stage_kept = true;
  bool fluid_enabled = false;
  bool keyed = false;  // order_key is kept (several ranks)
  bool rotation_enabled = false;
  bool rolling_enabled = false;
  // The walls' springs of the midpoint stage (wall_shear_stage, wall_roll_stage): the midpoint
  // rule needs them; velocity Verlet advances each spring once per step and keeps none.
  bool spring_stages = true;

  // Every array sized for n particles, zero (the optional ones its flags keep, fluid samples too).
  void resize(index_t n);
  // Keep the optional arrays that `like` keeps (the integrator's stages, rotation and rolling,
  // fluid samples, order keys): a store rebuilt outside its solver (migration, a restart) gets
  // its solver's layout. Arrays this store lacks are made, zero.
  void keep_layout_of(const ParticleStore& like);
  void enable_fluid();
  // Angular velocity, torque and wall springs, zero (frictional contacts).
  void enable_rotation();
  bool has_rotation() const { return rotation_enabled; }
  // The walls' rolling springs too (rolling resistance).
  void enable_rolling();
  // Velocity Verlet needs no stage positions: 24 bytes per particle less.
  void release_position_stage();
  bool has_fluid() const { return fluid_enabled; }
  bool has_position_stage() const { return position_stage_kept; }
  index_t stride() const { return count; }
  index_t owned_count() const;
  ParticleView view();
  // Reorder every array (but those skipped) so that new row r holds old row order[r].
  void permute(const std::vector<std::int32_t>& order, const PermuteSkip& skip = {});
  std::size_t memory_bytes() const;
};

}  // namespace fluidbed
