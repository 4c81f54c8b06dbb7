#include "particles/dem_solver.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <omp.h>

#include "core/reduce.hpp"
#include "particles/contact_force.hpp"

namespace fluidbed {

namespace {

struct StepReduction {
  double kinetic = 0.0;
  double overlap = 0.0;
  double travel_speed = 0.0;          // max |velocity that moved the particle this step|
  double speed = 0.0;                 // max |v| at the end of the step
  double speed_per_diameter = 0.0;    // max |v| / d_p, for CFL_p (Eq. 20)
  void merge(const StepReduction& o) {
    kinetic += o.kinetic;
    overlap = max_of(overlap, o.overlap);
    travel_speed = max_of(travel_speed, o.travel_speed);
    speed = max_of(speed, o.speed);
    speed_per_diameter = max_of(speed_per_diameter, o.speed_per_diameter);
  }
};

inline double norm3(const double* a, index_t s, index_t i) {
  return std::sqrt(a[i] * a[i] + a[s + i] * a[s + i] + a[2 * s + i] * a[2 * s + i]);
}

// End-of-step bookkeeping for particle i: kinetic energy, speeds, wrapping into the box.
inline void finish_particle(index_t i, const ParticleView& p, const BoxView& box,
                            StepReduction& acc) {
  const index_t s = p.stride;
  const double speed = norm3(p.velocity, s, i);
  acc.kinetic += 0.5 * speed * speed / p.inverse_mass[i];
  acc.speed = max_of(acc.speed, speed);
  acc.speed_per_diameter = max_of(acc.speed_per_diameter, speed / (2.0 * p.radius[i]));
  for (int d = 0; d < 3; ++d)
    if (!box.wall[d]) p.position[d * s + i] = wrap_periodic(p.position[d * s + i], box.lo[d], box.length[d]);
}

}  // namespace

DemSolver::DemSolver(const DemSettings& settings, ParticleStore particles)
    : settings_(settings), particles_(std::move(particles)) {
  if (settings_.time_step <= 0.0) throw std::invalid_argument("time_step must be positive");
  if (settings_.contact.stiffness <= 0.0) throw std::invalid_argument("stiffness must be positive");
  double max_radius = 0.0;
  for (double r : particles_.radius) max_radius = std::max(max_radius, r);
  bins_.setup(settings_.box, 2.0 * max_radius + settings_.contact.force_range + settings_.skin);
  schedule_.steps_since_sort = settings_.sort_interval;  // sort once at the start
  build_lists(true);
  refresh_start_of_step();
  compute_forces();
}

void DemSolver::refresh() {
  build_lists(false);
  refresh_start_of_step();
}

void DemSolver::refresh_start_of_step() {
  ParticleView p = particles_.view();
  max_speed_ = for_each_reduce<StepReduction>(p.count, [&](index_t i, StepReduction& acc) {
                 acc.speed = max_of(acc.speed, norm3(p.velocity, p.stride, i));
               }).speed;
}

void DemSolver::build_lists(bool allow_sort) {
  const double start = omp_get_wtime();
  ParticleView p = particles_.view();
  if (allow_sort && schedule_.steps_since_sort >= settings_.sort_interval) {
    bins_.assign(p.position, p.stride, p.count);
    particles_.permute(bins_.members);
    schedule_.steps_since_sort = 0;
    ++schedule_.sorts;
  }
  bins_.assign(p.position, p.stride, p.count);
  neighbors_.build(p.position, p.radius, p.stride, p.count, bins_, BoxView::from(settings_.box),
                   settings_.contact.force_range + settings_.skin);
  schedule_.displacement_bound = 0.0;
  ++schedule_.builds;
  schedule_.build_seconds += omp_get_wtime() - start;
}

// Rebuild when some particle may have moved (or will move within `lookahead`) by more than
// half the skin since the last build: then no pair can have entered the force range unlisted.
void DemSolver::ensure_lists(double lookahead) {
  if (schedule_.displacement_bound + lookahead > 0.5 * settings_.skin) build_lists(true);
}

void DemSolver::compute_forces() {
  ParticleView p = particles_.view();
  const ContactView c{p.position, p.velocity, p.stride, p.radius, p.inverse_mass,
                      neighbors_.row_start.data(), neighbors_.partner.data()};
  const BoxView box = BoxView::from(settings_.box);
  const SpringDashpot law = settings_.contact;
  for_each(p.count, [=](index_t i) {
    double f[3];
    contact_force(i, c, law, box, f);
    for (int d = 0; d < 3; ++d) p.force[d * p.stride + i] = f[d];
  });
}

// Explicit midpoint rule: stage 1 evaluates forces at (x_n, u_n) and writes the half-step
// state into the stage arrays; stage 2 evaluates forces there and completes the step. Each
// stage is one gather kernel: it reads one pair of arrays and writes the other.
void DemSolver::step_rk2() {
  const double dt = settings_.time_step;
  ensure_lists(0.5 * dt * max_speed_);
  ParticleView p = particles_.view();
  const index_t s = p.stride;
  const BoxView box = BoxView::from(settings_.box);
  const SpringDashpot law = settings_.contact;
  const auto g = settings_.gravity;
  const std::int32_t* rows = neighbors_.row_start.data();
  const std::int32_t* partners = neighbors_.partner.data();
  const ContactView now{p.position, p.velocity, s, p.radius, p.inverse_mass, rows, partners};
  const ContactView half{p.position_stage, p.velocity_stage, s, p.radius, p.inverse_mass, rows, partners};

  const auto first = for_each_reduce<StepReduction>(p.count, [=](index_t i, StepReduction& acc) {
    double f[3];
    acc.overlap = max_of(acc.overlap, contact_force(i, now, law, box, f));
    for (int d = 0; d < 3; ++d) {
      const index_t k = d * s + i;
      p.position_stage[k] = p.position[k] + 0.5 * dt * p.velocity[k];
      p.velocity_stage[k] = p.velocity[k] + 0.5 * dt * (f[d] * p.inverse_mass[i] + g[d]);
    }
  });
  auto second = for_each_reduce<StepReduction>(p.count, [=](index_t i, StepReduction& acc) {
    double f[3];
    contact_force(i, half, law, box, f);
    for (int d = 0; d < 3; ++d) {
      const index_t k = d * s + i;
      p.force[k] = f[d];
      p.position[k] += dt * p.velocity_stage[k];
      p.velocity[k] += dt * (f[d] * p.inverse_mass[i] + g[d]);
    }
    acc.travel_speed = max_of(acc.travel_speed, norm3(p.velocity_stage, s, i));
    finish_particle(i, p, box, acc);
  });
  second.overlap = first.overlap;
  schedule_.displacement_bound += dt * second.travel_speed;
  max_speed_ = second.speed;
  record(second.kinetic, second.overlap, second.speed_per_diameter);
}

// Velocity Verlet (kick-drift-kick), one force evaluation per step; the dashpot sees the
// half-step velocity, as in most DEM codes. Kernel A drifts into `position` and keeps u_{n+1/2} in velocity_stage;
// kernel B reads those and writes force and velocity.
void DemSolver::step_verlet() {
  const double dt = settings_.time_step;
  ParticleView p = particles_.view();
  const index_t s = p.stride;
  const BoxView box = BoxView::from(settings_.box);
  const SpringDashpot law = settings_.contact;
  const auto g = settings_.gravity;

  const auto drift = for_each_reduce<StepReduction>(p.count, [=](index_t i, StepReduction& acc) {
    for (int d = 0; d < 3; ++d) {
      const index_t k = d * s + i;
      p.velocity_stage[k] = p.velocity[k] + 0.5 * dt * (p.force[k] * p.inverse_mass[i] + g[d]);
      p.position[k] += dt * p.velocity_stage[k];
      if (!box.wall[d]) p.position[k] = wrap_periodic(p.position[k], box.lo[d], box.length[d]);
    }
    acc.travel_speed = max_of(acc.travel_speed, norm3(p.velocity_stage, s, i));
  });
  schedule_.displacement_bound += dt * drift.travel_speed;
  ensure_lists(0.0);
  p = particles_.view();
  const ContactView c{p.position, p.velocity_stage, s, p.radius, p.inverse_mass,
                      neighbors_.row_start.data(), neighbors_.partner.data()};
  const auto kick = for_each_reduce<StepReduction>(p.count, [=](index_t i, StepReduction& acc) {
    double f[3];
    acc.overlap = max_of(acc.overlap, contact_force(i, c, law, box, f));
    for (int d = 0; d < 3; ++d) {
      const index_t k = d * s + i;
      p.force[k] = f[d];
      p.velocity[k] = p.velocity_stage[k] + 0.5 * dt * (f[d] * p.inverse_mass[i] + g[d]);
    }
    finish_particle(i, p, box, acc);
  });
  max_speed_ = kick.speed;
  record(kick.kinetic, kick.overlap, kick.speed_per_diameter);
}

void DemSolver::record(double kinetic, double overlap, double max_speed_per_diameter) {
  diagnostics_.time.push_back(time);
  diagnostics_.kinetic_energy.push_back(kinetic);
  diagnostics_.max_overlap_ratio.push_back(overlap);
  diagnostics_.max_cfl.push_back(settings_.time_step * max_speed_per_diameter);
}

void DemSolver::advance(std::int64_t steps) {
  diagnostics_.clear();
  for (std::int64_t n = 0; n < steps; ++n) {
    ++step;
    time = static_cast<double>(step) * settings_.time_step;
    if (settings_.integrator == Integrator::rk2_midpoint)
      step_rk2();
    else
      step_verlet();
    ++schedule_.steps_since_sort;
  }
}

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
  return particles_.memory_bytes() + bins_.memory_bytes() + neighbors_.memory_bytes();
}

}  // namespace fluidbed
