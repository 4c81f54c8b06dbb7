// The particle (DEM) solver: particles under gravity and soft-sphere collisions (§2.2, §2.4),
// advanced with the paper's second-order Runge-Kutta scheme or velocity Verlet (§3.1, §3.3).
#pragma once
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include "core/box.hpp"
#include "core/health.hpp"
#include "particles/cell_bins.hpp"
#include "particles/contact_history.hpp"
#include "particles/contact_law.hpp"
#include "particles/frictional_sweep.hpp"
#include "particles/hertz_mindlin.hpp"
#include "particles/neighbor_list.hpp"
#include "particles/particle_block.hpp"
#include "particles/particle_exchange.hpp"
#include "particles/particle_store.hpp"
#include "particles/tangential_law.hpp"

namespace fluidbed {

enum class Integrator { rk2_midpoint, velocity_verlet };

struct DemSettings {
  Box box;
  std::array<double, 3> gravity{-9.81, 0.0, 0.0};  // [m/s^2], the paper's x is vertical
  // e = 0.9 as the case schema; the case derives k and lambda from the particles and the step
  SpringDashpot contact{1.0, SpringDashpot::damping_factor_for(0.9), 0.0};
  // Friction (zero by default: the paper's frictionless spheres, which do not rotate). With a
  // coefficient above zero the particles rotate and the frictional kernels run.
  TangentialSpring tangential;
  RollingSpring rolling;  // rolling resistance (with friction only)
  // Hertz-Mindlin instead of the linear springs (contact.force_range still applies); runs the
  // frictional kernels, with or without friction.
  bool hertz = false;
  HertzMindlin hertz_law;
  double time_step = 1e-5;      // Δt_p [s]
  double skin = 0.0;            // neighbour-list skin [m]
  Integrator integrator = Integrator::rk2_midpoint;
  std::int64_t sort_interval = 1;  // steps between re-sorts by bin (at the next list build)
  // advance() stops when the largest compression (pairs: over r_a + r_b; walls: over 2 r_a, so
  // 0.5 means a centre has reached the wall) exceeds this ratio; infinite: never (cases set 0.5).
  double max_overlap_ratio = HUGE_VAL;
};

// One record per step, kept for the last advance() call.
struct StepDiagnostics {
  std::vector<double> time, kinetic_energy, max_overlap_ratio, max_cfl;
  void clear() {
    time.clear();
    kinetic_energy.clear();
    max_overlap_ratio.clear();
    max_cfl.clear();
  }
};

// Neighbour-list bookkeeping that decides when lists are rebuilt and particles re-sorted; part
// of the state so that a restart rebuilds at the same steps.
//
// Travel is measured in a frame moving at frame_velocity, the same for every particle: if each
// particle's displacement since the build differs from the frame's by at most the bound, any
// pair's separation changed by at most twice the bound, so the lists stay complete while the
// bound is below half the skin. A bed that falls or rises as a whole then needs no rebuilds.
// The frame moves along walled directions only (so a centre strays at most half a skin beyond a
// periodic side); each scheduled build sets it to the middle of the velocity range there.
struct ListSchedule {
  double displacement_bound = 0.0;  // upper bound of any particle's travel relative to the frame
  std::array<double, 3> frame_velocity{0.0, 0.0, 0.0};  // [m/s]
  std::int64_t steps_since_sort = 0;
  std::int64_t builds = 0;
  std::int64_t sorts = 0;
  double build_seconds = 0.0;  // wall time spent binning, sorting and building lists
};

// Forces from outside the particle phase, evaluated inside the step kernels at each stage's
// velocity (the drag of the coupling, cpp/coupling/fluid_force.hpp). The default adds nothing.
struct NoExternalForce {
  static constexpr bool active = false;
  static constexpr bool vectorizable = true;  // a law whose force() the step kernels may run as vector lanes
  FLUIDBED_INLINE void force(index_t, const double*, double*) const {}
  FLUIDBED_INLINE void record(index_t, const double*) const {}
};

// Whether every particle has the same mass and diameter (the paper's beds): the per-step
// bookkeeping then needs no division per particle.
struct Uniformity {
  bool mass = false, diameter = false;
  double mass_value = 0.0, diameter_value = 0.0;
};

namespace dem_detail {
struct StepReduction;
}

class DemSolver {
 public:
  // `exchange`: the decomposition's share of the particles (particle_exchange.hpp); null: one
  // rank. With several ranks `particles` are the rank's own.
  DemSolver(const DemSettings& settings, ParticleStore particles, std::unique_ptr<ParticleExchange> exchange = nullptr);

  void advance(std::int64_t steps);
  // The same with an external force law: external.force(i, u[3], f[3]) gives the force on
  // particle i moving at u; external.record(i, f) is called once per step with the force of
  // the step's representative stage (for the two-way coupling's exchange term). append keeps
  // the step records of the calls before (a chunk of gas steps records all its particle steps).
  template <class External>
  void advance_with(std::int64_t steps, const External& external, bool append = false);
  // Re-derive lists and start-of-step quantities after the state was overwritten (restart).
  void refresh();
  // Replace the particles (a restart on several ranks: this rank's own, with their order
  // keys); refresh() follows.
  void load_particles(ParticleStore particles);
  // Frees this rank's particles before load_particles brings a checkpoint's (a restart on
  // several ranks), so that the two stores never exist at once; the store's kind stays.
  void release_particles();

  ParticleStore& particles() { return particles_; }
  const DemSettings& settings() const { return settings_; }
  const StepDiagnostics& diagnostics() const { return diagnostics_; }
  ListSchedule& schedule() { return schedule_; }
  // The first failed step, if any (core/health.hpp); advance() stops at it.
  const Health& health() const { return health_; }
  double time = 0.0;
  std::int64_t step = 0;

  double kinetic_energy() const;  // of all ranks' particles
  int ranks() const { return exchange_->ranks(); }
  ExchangeTraffic exchange_traffic() const { return exchange_->traffic(); }
  std::size_t memory_bytes() const;
  std::size_t neighbor_entries() const { return neighbors_.pair_entries(); }  // listed pairs (half list)
  const NeighborList& neighbor_list() const { return neighbors_; }
  // The kernels of frictional_steps.hpp (rotation, springs by id): with friction or Hertz-Mindlin.
  bool frictional() const { return settings_.tangential.active() || settings_.hertz; }
  // The pairs' tangential springs now (a checkpoint's), and a checkpoint's taken up at the
  // next list build (refresh()).
  std::vector<PairSpring> pair_springs() const { return history_.springs(particles_.id.data(), particles_.count); }
  void load_pair_springs(std::vector<PairSpring> springs) { history_.load(std::move(springs)); }

 private:
  void build_lists(bool allow_sort, const std::vector<double>* frame_from_velocity, PermuteSkip skip);
  void keep_springs_across_ranks();
  void set_list_frame(const double* velocity);
  void refresh_start_of_step();
  void ensure_lists(double lookahead, const std::vector<double>* frame_from_velocity, const PermuteSkip& skip);
  template <class External>
  void step_rk2(const External& external, bool first_of_advance, bool last_of_advance);
  template <class External>
  void step_verlet(const External& external, bool drifted, bool drift_next);
  template <class External>
  void step_frictional_rk2(const External& external);
  template <class External>
  void step_frictional_verlet(const External& external, bool drifted, bool drift_next);
  void compute_forces();
  void compute_frictional_forces();
  FrictionalLaws frictional_laws() const {
    FrictionalLaws laws{settings_.contact, settings_.tangential, settings_.rolling, settings_.rolling.active()};
    laws.uniform_mass = uniformity_.mass && settings_.contact.uniform_mass;
    laws.hertz = settings_.hertz;
    laws.hertz_law = settings_.hertz_law;
    if (laws.uniform_mass) {
      laws.pair_reduced_mass = 0.5 * uniformity_.mass_value;
      laws.pair_tangential_damping = settings_.tangential.damping(0.5 * uniformity_.mass_value);
      laws.wall_tangential_damping = settings_.tangential.damping(uniformity_.mass_value);
    }
    return laws;
  }
  // Without stage arrays (velocity Verlet, which never reads or writes them) the stage slots
  // name the step's own arrays.
  SpringSet shear_springs() { return spring_set(history_.shear, history_.shear_stage, particles_.wall_shear, particles_.wall_shear_stage); }
  // (with rolling resistance; null arrays without it, which the kernels then never touch)
  SpringSet rolling_springs() { return spring_set(history_.roll, history_.roll_stage, particles_.wall_roll, particles_.wall_roll_stage); }
  static SpringSet spring_set(std::vector<double>& pair, std::vector<double>& pair_stage, std::vector<double>& wall,
                              std::vector<double>& wall_stage) {
    return {pair.data(), pair_stage.empty() ? pair.data() : pair_stage.data(), wall.data(),
            wall_stage.empty() ? wall.data() : wall_stage.data()};
  }
  void mark_wall_contacts();
  // The radius the contact kernels may assume for every particle (PairView), or 0.
  double common_radius() const {
    return uniformity_.mass && uniformity_.diameter ? 0.5 * uniformity_.diameter_value : 0.0;
  }
  void finish_step(const dem_detail::StepReduction& r);
  void record(double kinetic, double overlap, double max_speed_per_diameter);
  // The largest values of a step's reduction across ranks (the sum, kinetic, stays the rank's
  // own until the end of advance()); a non-finite energy on any rank is flagged to all, so all
  // stop at the same step.
  void reduce_across_ranks(dem_detail::StepReduction& r) const;
  void set_uniformity();
  void set_order_keys();

  DemSettings settings_;
  ParticleStore particles_;
  std::unique_ptr<ParticleExchange> exchange_;
  std::vector<std::int32_t> order_;  // scratch of the sorts
  std::int64_t id_span_ = 1;         // largest id + 1 (the order key's factor)
  ParticleBlock block_;  // the decomposition's block: migration (periodic wrap) and partner images
  CellBins bins_;
  NeighborList neighbors_;
  ListSchedule schedule_;
  StepDiagnostics diagnostics_;
  Health health_;
  double lookahead_speed_ = 0.0;  // max |v - frame velocity| at the start of the next step (rk2)
  Uniformity uniformity_;
  double pending_travel2_ = 0.0;     // Verlet: max |u_{n+1/2} - frame|^2 of a drift done in the last sweep
  std::vector<double> cross_value_;  // pair forces of the list's cross entries (scratch)
  ContactHistory history_;           // frictional contacts: the pairs' tangential springs
  std::vector<double> frictional_accumulate_;  // the frictional sweep's partner sums (zero between sweeps)
  std::vector<std::uint8_t> frictional_received_;  // whether a particle has any there (zero between sweeps)
  PartnerSums partner_sums() { return {frictional_accumulate_.data(), frictional_received_.data()}; }
};

}  // namespace fluidbed

#include "particles/dem_steps.hpp"
#include "particles/frictional_steps.hpp"
