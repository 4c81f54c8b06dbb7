#include "particles/dem_solver.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <omp.h>

#include "core/reduce.hpp"

namespace fluidbed {


DemSolver::DemSolver(const DemSettings& settings, ParticleStore particles, std::unique_ptr<ParticleExchange> exchange)
    : settings_(settings), particles_(std::move(particles)),
      exchange_(exchange ? std::move(exchange) : std::make_unique<LocalExchange>(settings.box)), block_(settings.box) {
  if (settings_.integrator == Integrator::velocity_verlet) particles_.release_position_stage();
  if (settings_.time_step <= 0.0) throw std::invalid_argument("time_step must be positive");
  if (settings_.contact.stiffness <= 0.0) throw std::invalid_argument("stiffness must be positive");
  const TangentialSpring& t = settings_.tangential;
  if (!(t.friction >= 0.0 && t.wall_friction >= 0.0)) throw std::invalid_argument("friction coefficients must be >= 0");
  if (settings_.hertz && !(settings_.hertz_law.effective_young > 0.0 && settings_.hertz_law.effective_shear > 0.0))
    throw std::invalid_argument("Hertz-Mindlin needs a positive Young's modulus and a Poisson ratio in (-1, 0.5]");
  if (frictional()) {
    if (!settings_.hertz && !(t.stiffness > 0.0)) throw std::invalid_argument("tangential stiffness must be positive with friction");
    if (!(t.damping_factor >= 0.0)) throw std::invalid_argument("tangential damping must be >= 0");
    const bool midpoint = settings_.integrator == Integrator::rk2_midpoint;
    particles_.spring_stages = midpoint;  // velocity Verlet keeps no stage springs
    history_.stages = midpoint;
    particles_.enable_rotation();
    const RollingSpring& r = settings_.rolling;
    if (!(r.friction >= 0.0 && r.wall_friction >= 0.0 && r.damping_ratio >= 0.0))
      throw std::invalid_argument("rolling friction and damping must be >= 0");
    if (r.active()) particles_.enable_rolling();
  } else if (settings_.rolling.active()) {
    throw std::invalid_argument("rolling resistance needs sliding friction (friction or wall_friction > 0)");
  }
  if (!(settings_.max_overlap_ratio > 0.0)) throw std::invalid_argument("max_overlap_ratio must be positive");
  // Several ranks reassemble their stores at every scheduled build, so that is when canonical
  // order is restored; one rank with a longer interval would sum in another order.
  if (exchange_->ranks() > 1) {
    if (settings_.sort_interval != 1) throw std::invalid_argument("sort_interval must be 1 on several ranks");
    particles_.keyed = true;
    particles_.order_key.assign(static_cast<std::size_t>(particles_.count), 0);
  }
  set_uniformity();
  double largest_radius = 0.0;
  for (double r : particles_.radius) largest_radius = std::max(largest_radius, r);
  exchange_->max_all(&largest_radius, 1);
  const double reach = 2.0 * largest_radius + settings_.contact.force_range + settings_.skin;
  const auto global_bins = CellBins::bins_for(settings_.box, reach);
  double bin_size[3];
  for (int d = 0; d < 3; ++d) bin_size[d] = settings_.box.length[d] / global_bins[d];
  bins_.setup(settings_.box, reach, exchange_->windows(global_bins, bin_size[0], bin_size[1], bin_size[2], reach));
  double largest_id = 0.0;
  for (std::int64_t id : particles_.id) largest_id = std::max(largest_id, static_cast<double>(id));
  exchange_->max_all(&largest_id, 1);
  id_span_ = static_cast<std::int64_t>(largest_id) + 1;
  if (particles_.keyed && static_cast<double>(bins_.global_bin_count()) * static_cast<double>(id_span_) > 9.0e18)
    throw std::invalid_argument("too many bins and particle ids for the 64-bit order key of several ranks");
  schedule_.steps_since_sort = settings_.sort_interval;  // sort once at the start
  build_lists(true, &particles_.velocity, {});
  exchange_->refresh(particles_, {&particles_.velocity});
  if (frictional()) exchange_->refresh(particles_, {&particles_.angular_velocity});
  refresh_start_of_step();
  compute_forces();
}

// One mass or one diameter for every particle of every rank (from the extremes across ranks).
void DemSolver::set_uniformity() {
  double extremes[4] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL, -HUGE_VAL};  // max, -min of 1/m, then of r
  for (index_t i = 0; i < particles_.count; ++i) {
    extremes[0] = std::max(extremes[0], particles_.inverse_mass[static_cast<std::size_t>(i)]);
    extremes[1] = std::max(extremes[1], -particles_.inverse_mass[static_cast<std::size_t>(i)]);
    extremes[2] = std::max(extremes[2], particles_.radius[static_cast<std::size_t>(i)]);
    extremes[3] = std::max(extremes[3], -particles_.radius[static_cast<std::size_t>(i)]);
  }
  exchange_->max_all(extremes, 4);
  if (extremes[0] == -extremes[1] && std::isfinite(extremes[0])) {
    uniformity_ = {true, false, 1.0 / extremes[0], 0.0};
    settings_.contact.set_uniform_mass(uniformity_.mass_value);
  }
  if (extremes[2] == -extremes[3] && std::isfinite(extremes[2])) {
    uniformity_.diameter = true;
    uniformity_.diameter_value = 2.0 * extremes[2];
  }
}

void DemSolver::refresh() {
  // An extra build that the uninterrupted run did not make: keep the travel bound, so the next
  // rebuild (and re-sort) happens at the same step as it would have. On several ranks the
  // particles are handed to their blocks and ghosts gathered first, then put in the order of
  // their keys (the order of the last sort) rather than sorted anew.
  const double bound = schedule_.displacement_bound;
  if (particles_.keyed) {
    keep_springs_across_ranks();
    exchange_->redistribute(particles_);
    std::vector<std::int32_t> by_key(static_cast<std::size_t>(particles_.count));
    for (std::size_t r = 0; r < by_key.size(); ++r) by_key[r] = static_cast<std::int32_t>(r);
    const auto& key = particles_.order_key;
    std::sort(by_key.begin(), by_key.end(), [&](std::int32_t a, std::int32_t b) { return key[static_cast<std::size_t>(a)] < key[static_cast<std::size_t>(b)]; });
    particles_.permute(by_key);
    exchange_->permuted(by_key);
  }
  if (frictional()) mark_wall_contacts();
  build_lists(false, nullptr, {});
  schedule_.displacement_bound = bound;
  exchange_->refresh(particles_, {&particles_.position, &particles_.velocity, &particles_.velocity_stage});
  if (particles_.has_position_stage()) exchange_->refresh(particles_, {&particles_.position_stage});
  if (frictional()) exchange_->refresh(particles_, {&particles_.angular_velocity, &particles_.angular_velocity_stage});
  refresh_start_of_step();
}

// Several ranks, before the store is redistributed: the springs of the pairs in contact keyed by
// id while the list still matches the store, and handed to the ranks the ghosts went to
// (rank_exchange.cpp), so that a particle's new owner holds its contacts' springs. The build's
// own remember() then keeps them.
void DemSolver::keep_springs_across_ranks() {
  if (!frictional()) return;
  history_.remember(particles_.id.data(), particles_.count);
  exchange_->share_springs(particles_, history_);
  history_.hold();
}

// After the wall springs were overwritten (a restart): a wall is touched where its spring is
// stretched, which is all the kernels need to know (a touched wall with an unstretched spring
// releases nothing).
void DemSolver::mark_wall_contacts() {
  ParticleView p = particles_.view();
  for_each(p.count, [=](index_t i) {
    std::uint8_t bits = 0;
    for (int side = 0; side < wall_sides; ++side)
      for (int d = 0; d < 3; ++d)
        for (const double* springs : {p.wall_shear, p.wall_shear_stage, p.wall_roll, p.wall_roll_stage})
          if (springs != nullptr && springs[(3 * side + d) * p.stride + i] != 0.0) bits = static_cast<std::uint8_t>(bits | (1u << side));
    p.wall_contacts[i] = bits;
  });
}

void DemSolver::load_particles(ParticleStore particles) {
  if (particles_.keyed && particles.order_key.size() != static_cast<std::size_t>(particles.count))
    throw std::invalid_argument("on several ranks the particles need their order keys");
  particles.keep_layout_of(particles_);  // the arrays the solver and its coupling keep, zero until set
  particles_ = std::move(particles);
}

void DemSolver::release_particles() {
  ParticleStore empty;
  empty.keep_layout_of(particles_);  // no rows, the layout load_particles gives the next store
  particles_ = std::move(empty);
  exchange_->discard_plan();  // its rows named the store just freed
}

// The key of the common storage order, from the whole box's bin (at this sort) and the id.
void DemSolver::set_order_keys() {
  const ParticleView p = particles_.view();
  std::int64_t* key = particles_.order_key.data();
  const std::int64_t* id = particles_.id.data();
  const CellBins& bins = bins_;
  const std::int64_t span = id_span_;
  for_each(p.count, [=, &bins](index_t i) {
    const std::int64_t bin = (std::int64_t(bins.global_coordinate(0, p.position[i])) * bins.global_bins[1] +
                              bins.global_coordinate(1, p.position[p.stride + i])) * bins.global_bins[2] +
                             bins.global_coordinate(2, p.position[2 * p.stride + i]);
    key[i] = bin * span + id[i];
  });
}

void DemSolver::refresh_start_of_step() {
  ParticleView p = particles_.view();
  const auto frame = schedule_.frame_velocity;
  double frame_speed2 = for_each_reduce<dem_detail::StepReduction>(p.count, [&](index_t i, dem_detail::StepReduction& acc) {
                          if (p.owned(i)) acc.frame_speed2 = max_of(acc.frame_speed2, dem_detail::relative_norm2(p.velocity, p.stride, i, frame));
                        }).frame_speed2;
  exchange_->max_all(&frame_speed2, 1);
  lookahead_speed_ = std::sqrt(frame_speed2);
}

namespace {
struct VelocityRange {
  double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL};
  double hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
  void merge(const VelocityRange& o) {
    for (int d = 0; d < 3; ++d) {
      lo[d] = std::min(lo[d], o.lo[d]);
      hi[d] = std::max(hi[d], o.hi[d]);
    }
  }
};
}  // namespace

// The middle of the velocity range along each walled direction: the frame in which the
// largest speed is smallest, for motion along the walls' normal (ListSchedule).
void DemSolver::set_list_frame(const double* velocity) {
  const ParticleView p = particles_.view();
  const BoxView box = block_.view();
  VelocityRange range = for_each_reduce<VelocityRange>(p.count, [=](index_t i, VelocityRange& acc) {
    if (!p.owned(i)) return;
    for (int d = 0; d < 3; ++d) {
      acc.lo[d] = std::min(acc.lo[d], velocity[d * p.stride + i]);
      acc.hi[d] = std::max(acc.hi[d], velocity[d * p.stride + i]);
    }
  });
  double extremes[6];
  for (int d = 0; d < 3; ++d) extremes[d] = -range.lo[d], extremes[3 + d] = range.hi[d];
  exchange_->max_all(extremes, 6);
  for (int d = 0; d < 3; ++d)
    schedule_.frame_velocity[d] = box.wall[d] && std::isfinite(extremes[3 + d]) ? 0.5 * (extremes[3 + d] - extremes[d]) : 0.0;
}

// A scheduled build (allow_sort) first redistributes the particles (with one block: wraps
// positions into the box; particle_exchange.hpp) and, every sort_interval steps, sorts them
// into canonical order (cell_bins.hpp), which also lets the search take half the stencil
// (neighbor_list.cpp). Between builds they may pass a periodic side by up to half the skin; the
// list's images account for that. With frame_from_velocity, the frame of the travel bound is
// set from those velocities (the ones the particles will move with next). `skip` names the
// arrays the sort may leave as they are at this point of the step.
void DemSolver::build_lists(bool allow_sort, const std::vector<double>* frame_from_velocity, PermuteSkip skip) {
  const double start = omp_get_wtime();
  if (allow_sort && particles_.keyed) keep_springs_across_ranks();
  if (frictional()) history_.remember(particles_.id.data(), particles_.count);  // ids of the list's order
  if (allow_sort) exchange_->redistribute(particles_, skip);
  ParticleView p = particles_.view();
  bins_.assign(p.position, p.stride, p.count);
  if (allow_sort && schedule_.steps_since_sort >= settings_.sort_interval) {
    skip.radius_uniform = uniformity_.diameter;
    skip.inverse_mass_uniform = uniformity_.mass;
    bins_.canonical_order(particles_.id.data(), order_);
    particles_.permute(order_, skip);
    exchange_->permuted(order_);
    bins_.mark_sorted();
    if (particles_.keyed) set_order_keys();
    schedule_.steps_since_sort = 0;
    ++schedule_.sorts;
  }
  neighbors_.build(p.position, p.radius, p.stride, p.count, bins_, block_.view(),
                   settings_.contact.force_range + settings_.skin, omp_get_max_threads(), p.ghost);
  if (frictional()) {
    history_.adopt(neighbors_, particles_.id.data(), p.count, settings_.rolling.active());
    frictional_accumulate_.assign(static_cast<std::size_t>(frictional_width(frictional_laws()) * p.count), 0.0);
    frictional_received_.assign(static_cast<std::size_t>(p.count), 0);
  }
  if (frame_from_velocity != nullptr) set_list_frame(frame_from_velocity->data());
  schedule_.displacement_bound = 0.0;
  ++schedule_.builds;
  schedule_.build_seconds += omp_get_wtime() - start;
}

// Rebuild when some particle may have moved (or will move within `lookahead`) by more than
// half the skin since the last build: then no pair can have entered the force range unlisted.
void DemSolver::ensure_lists(double lookahead, const std::vector<double>* frame_from_velocity, const PermuteSkip& skip) {
  if (schedule_.displacement_bound + lookahead > 0.5 * settings_.skin) build_lists(true, frame_from_velocity, skip);
}

void DemSolver::compute_forces() {
  if (frictional()) return compute_frictional_forces();
  ParticleView p = particles_.view();
  const PairView c{p.position, p.velocity, p.stride, p.radius, p.inverse_mass, common_radius()};
  const index_t s = p.stride;
  sweep_contacts<dem_detail::StepReduction>(c, neighbors_, settings_.contact, block_.view(), p.force,
                                            cross_value_, true, [=](index_t i0, int n, const ForceBatch& fb, dem_detail::StepReduction&) {
                                              fb.store(p.force, s, i0, n);
                                            });
}

// The forces and torques of the current state, leaving every spring as it is.
void DemSolver::compute_frictional_forces() {
  const ParticleView p = particles_.view();
  const RotatingView now{p.wall_contacts, p.position, p.velocity, p.angular_velocity, p.radius, p.inverse_mass, p.stride, common_radius()};
  sweep_frictional<ContactReduction>(now, neighbors_, history_, frictional_laws(), block_.view(), ShearPass::read_only(),
                                     shear_springs(), rolling_springs(), partner_sums(), cross_value_,
                                     [=](index_t i0, int n, const TorqueBatch& batch, ContactReduction&) {
                                       for (int d = 0; d < 3; ++d)
                                         for (int k = 0; k < n; ++k) {
                                           p.force[d * p.stride + i0 + k] = batch.f[d][k];
                                           p.torque[d * p.stride + i0 + k] = batch.torque[d][k];
                                         }
                                     });
}

void DemSolver::reduce_across_ranks(dem_detail::StepReduction& r) const {
  if (exchange_->ranks() == 1) return;
  double largest[6] = {r.overlap, r.travel_speed2, r.speed2, r.frame_speed2, r.speed2_per_diameter2,
                       std::isfinite(r.kinetic) ? 0.0 : 1.0};
  exchange_->max_all(largest, 6);
  r.overlap = largest[0];
  r.travel_speed2 = largest[1];
  r.speed2 = largest[2];
  r.frame_speed2 = largest[3];
  r.speed2_per_diameter2 = largest[4];
  if (largest[5] > 0.0) r.kinetic = HUGE_VAL * 0.0;  // NaN: some rank's energy is not finite
}

void DemSolver::finish_step(const dem_detail::StepReduction& r) {
  lookahead_speed_ = std::sqrt(r.frame_speed2);
  const double kinetic = 0.5 * r.kinetic * (uniformity_.mass ? uniformity_.mass_value : 1.0);
  const double speed_per_diameter = uniformity_.diameter ? std::sqrt(r.speed2) / uniformity_.diameter_value
                                                         : std::sqrt(r.speed2_per_diameter2);
  record(kinetic, r.overlap, speed_per_diameter);
}

void DemSolver::record(double kinetic, double overlap, double max_speed_per_diameter) {
  diagnostics_.time.push_back(time);
  diagnostics_.kinetic_energy.push_back(kinetic);  // the rank's share until advance() ends
  diagnostics_.max_overlap_ratio.push_back(overlap);
  diagnostics_.max_cfl.push_back(settings_.time_step * max_speed_per_diameter);
  // A non-finite velocity makes the energy sum non-finite, and a non-finite position comes only
  // from a non-finite velocity: one test of a number already reduced covers both.
  if (!std::isfinite(kinetic)) health_.fail(HealthIssue::particle_not_finite, step, kinetic);
  else if (overlap > settings_.max_overlap_ratio) health_.fail(HealthIssue::overlap, step, overlap);
}

void DemSolver::advance(std::int64_t steps) { advance_with(steps, NoExternalForce{}); }

double DemSolver::kinetic_energy() const {
  const index_t s = particles_.count;
  const double* v = particles_.velocity.data();
  const double* inv_m = particles_.inverse_mass.data();
  const std::uint8_t* ghost = particles_.ghost.empty() ? nullptr : particles_.ghost.data();
  double energy = reduce_sum(s, [=](index_t i) {
    if (ghost != nullptr && ghost[i]) return 0.0;  // a ghost: its owner counts it
    const double v2 = v[i] * v[i] + v[s + i] * v[s + i] + v[2 * s + i] * v[2 * s + i];
    return 0.5 * v2 / inv_m[i];
  });
  exchange_->sum_all(&energy, 1);
  return energy;
}

std::size_t DemSolver::memory_bytes() const {
  return particles_.memory_bytes() + bins_.memory_bytes() + neighbors_.memory_bytes() +
         (cross_value_.capacity() + frictional_accumulate_.capacity()) * sizeof(double) + frictional_received_.capacity() +
         history_.memory_bytes();
}

}  // namespace fluidbed
