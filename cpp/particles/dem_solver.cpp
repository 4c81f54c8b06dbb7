#include "particles/dem_solver.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <omp.h>

#include "core/reduce.hpp"

namespace fluidbed {


DemSolver::DemSolver(const DemSettings& settings, ParticleStore particles)
    : settings_(settings), particles_(std::move(particles)), block_(settings.box) {
  if (settings_.integrator == Integrator::velocity_verlet) particles_.release_position_stage();
  if (settings_.time_step <= 0.0) throw std::invalid_argument("time_step must be positive");
  if (settings_.contact.stiffness <= 0.0) throw std::invalid_argument("stiffness must be positive");
  if (!(settings_.max_overlap_ratio > 0.0)) throw std::invalid_argument("max_overlap_ratio must be positive");
  double max_radius = 0.0;
  for (double r : particles_.radius) max_radius = std::max(max_radius, r);
  auto all_equal = [](const std::vector<double>& v) {
    return !v.empty() && std::all_of(v.begin(), v.end(), [&](double x) { return x == v[0]; });
  };
  if (all_equal(particles_.inverse_mass)) {
    uniformity_ = {true, false, 1.0 / particles_.inverse_mass[0], 0.0};
    settings_.contact.set_uniform_mass(uniformity_.mass_value);
  }
  if (all_equal(particles_.radius)) {
    uniformity_.diameter = true;
    uniformity_.diameter_value = 2.0 * particles_.radius[0];
  }
  bins_.setup(settings_.box, 2.0 * max_radius + settings_.contact.force_range + settings_.skin);
  schedule_.steps_since_sort = settings_.sort_interval;  // sort once at the start
  build_lists(true, particles_.velocity.data(), {});
  refresh_start_of_step();
  compute_forces();
}

void DemSolver::refresh() {
  // An extra build that the uninterrupted run did not make: keep the travel bound, so the next
  // rebuild (and re-sort) happens at the same step as it would have.
  const double bound = schedule_.displacement_bound;
  build_lists(false, nullptr, {});
  schedule_.displacement_bound = bound;
  refresh_start_of_step();
}

void DemSolver::refresh_start_of_step() {
  ParticleView p = particles_.view();
  const auto frame = schedule_.frame_velocity;
  lookahead_speed_ = std::sqrt(for_each_reduce<dem_detail::StepReduction>(p.count, [&](index_t i, dem_detail::StepReduction& acc) {
                                 acc.frame_speed2 = max_of(acc.frame_speed2, dem_detail::relative_norm2(p.velocity, p.stride, i, frame));
                               }).frame_speed2);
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
  const VelocityRange range = for_each_reduce<VelocityRange>(p.count, [=](index_t i, VelocityRange& acc) {
    for (int d = 0; d < 3; ++d) {
      acc.lo[d] = std::min(acc.lo[d], velocity[d * p.stride + i]);
      acc.hi[d] = std::max(acc.hi[d], velocity[d * p.stride + i]);
    }
  });
  for (int d = 0; d < 3; ++d)
    schedule_.frame_velocity[d] = box.wall[d] && p.count > 0 ? 0.5 * (range.lo[d] + range.hi[d]) : 0.0;
}

// A scheduled build (allow_sort) first migrates particles (with one block: wraps positions into
// the box) and, every sort_interval steps, re-sorts them by bin, which also lets the search take
// half the stencil (neighbor_list.cpp). Between builds they may pass a periodic side by up to
// half the skin; the list's images account for that. With frame_from_velocity, the frame of the
// travel bound is set from those velocities (the ones the particles will move with next). `skip`
// names the arrays the sort may leave as they are at this point of the step.
void DemSolver::build_lists(bool allow_sort, const double* frame_from_velocity, PermuteSkip skip) {
  const double start = omp_get_wtime();
  ParticleView p = particles_.view();
  if (allow_sort) block_.migrate(p);
  bins_.assign(p.position, p.stride, p.count);
  if (allow_sort && schedule_.steps_since_sort >= settings_.sort_interval) {
    skip.radius_uniform = uniformity_.diameter;
    skip.inverse_mass_uniform = uniformity_.mass;
    particles_.permute(bins_.members, skip);
    bins_.mark_sorted();
    schedule_.steps_since_sort = 0;
    ++schedule_.sorts;
  }
  neighbors_.build(p.position, p.radius, p.stride, p.count, bins_, block_.view(),
                   settings_.contact.force_range + settings_.skin, omp_get_max_threads());
  if (frame_from_velocity != nullptr) set_list_frame(frame_from_velocity);
  schedule_.displacement_bound = 0.0;
  ++schedule_.builds;
  schedule_.build_seconds += omp_get_wtime() - start;
}

// Rebuild when some particle may have moved (or will move within `lookahead`) by more than
// half the skin since the last build: then no pair can have entered the force range unlisted.
void DemSolver::ensure_lists(double lookahead, const double* frame_from_velocity, const PermuteSkip& skip) {
  if (schedule_.displacement_bound + lookahead > 0.5 * settings_.skin) build_lists(true, frame_from_velocity, skip);
}

void DemSolver::compute_forces() {
  ParticleView p = particles_.view();
  const PairView c{p.position, p.velocity, p.stride, p.radius, p.inverse_mass, common_radius()};
  const index_t s = p.stride;
  sweep_contacts<dem_detail::StepReduction>(c, neighbors_, settings_.contact, block_.view(), p.force,
                                            cross_value_, true, [=](index_t i0, int n, const ForceBatch& fb, dem_detail::StepReduction&) {
                                              fb.store(p.force, s, i0, n);
                                            });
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
  diagnostics_.kinetic_energy.push_back(kinetic);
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
  return reduce_sum(s, [=](index_t i) {
    const double v2 = v[i] * v[i] + v[s + i] * v[s + i] + v[2 * s + i] * v[2 * s + i];
    return 0.5 * v2 / inv_m[i];
  });
}

std::size_t DemSolver::memory_bytes() const {
  return particles_.memory_bytes() + bins_.memory_bytes() + neighbors_.memory_bytes() +
         cross_value_.capacity() * sizeof(double);
}

}  // namespace fluidbed
