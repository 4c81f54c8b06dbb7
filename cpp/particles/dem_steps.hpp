// The step kernels of DemSolver, templated on the external force law so that the coupling's
// drag is evaluated inside the same fused loops (no extra pass, no virtual call).
#pragma once
#include <cmath>

#include "core/reduce.hpp"
#include "particles/contact_force.hpp"

namespace fluidbed {

namespace dem_detail {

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

FLUIDBED_INLINE double norm3(const double* a, index_t s, index_t i) {
  return std::sqrt(a[i] * a[i] + a[s + i] * a[s + i] + a[2 * s + i] * a[2 * s + i]);
}

// End-of-step bookkeeping for particle i: kinetic energy, speeds, wrapping into the box.
FLUIDBED_INLINE void finish_particle(index_t i, const ParticleView& p, const BoxView& box,
                            StepReduction& acc) {
  const index_t s = p.stride;
  const double speed = norm3(p.velocity, s, i);
  acc.kinetic += 0.5 * speed * speed / p.inverse_mass[i];
  acc.speed = max_of(acc.speed, speed);
  acc.speed_per_diameter = max_of(acc.speed_per_diameter, speed / (2.0 * p.radius[i]));
  for (int d = 0; d < 3; ++d)
    if (!box.wall[d]) p.position[d * s + i] = wrap_periodic(p.position[d * s + i], box.lo[d], box.length[d]);
}

}  // namespace dem_detail

// Add the external force on particle i moving at velocity (component-major, stride s) to f;
// record it when this evaluation is the step's representative one.
template <class External>
FLUIDBED_INLINE void add_external_force(const External& external, index_t i, const double* velocity, index_t s,
                                        double f[3], bool record) {
  if constexpr (External::active) {
    const double u[3] = {velocity[i], velocity[s + i], velocity[2 * s + i]};
    double fe[3];
    external.force(i, u, fe);
    if (record) external.record(i, fe);
    for (int d = 0; d < 3; ++d) f[d] += fe[d];
  }
}


// Explicit midpoint rule: stage 1 evaluates forces at (x_n, u_n) and writes the half-step
// state into the stage arrays; stage 2 evaluates forces there and completes the step. Each
// stage is one gather kernel: it reads one pair of arrays and writes the other.
template <class External>
void DemSolver::step_rk2(const External& external) {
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

  const auto first = for_each_reduce<dem_detail::StepReduction>(p.count, [=](index_t i, dem_detail::StepReduction& acc) {
    double f[3];
    acc.overlap = max_of(acc.overlap, contact_force(i, now, law, box, f));
    add_external_force(external, i, p.velocity, s, f, false);
    for (int d = 0; d < 3; ++d) {
      const index_t k = d * s + i;
      p.position_stage[k] = p.position[k] + 0.5 * dt * p.velocity[k];
      p.velocity_stage[k] = p.velocity[k] + 0.5 * dt * (f[d] * p.inverse_mass[i] + g[d]);
    }
  });
  auto second = for_each_reduce<dem_detail::StepReduction>(p.count, [=](index_t i, dem_detail::StepReduction& acc) {
    double f[3];
    contact_force(i, half, law, box, f);
    add_external_force(external, i, p.velocity_stage, s, f, true);
    for (int d = 0; d < 3; ++d) {
      const index_t k = d * s + i;
      p.force[k] = f[d];
      p.position[k] += dt * p.velocity_stage[k];
      p.velocity[k] += dt * (f[d] * p.inverse_mass[i] + g[d]);
    }
    acc.travel_speed = max_of(acc.travel_speed, dem_detail::norm3(p.velocity_stage, s, i));
    dem_detail::finish_particle(i, p, box, acc);
  });
  second.overlap = first.overlap;
  schedule_.displacement_bound += dt * second.travel_speed;
  max_speed_ = second.speed;
  record(second.kinetic, second.overlap, second.speed_per_diameter);
}

// Velocity Verlet (kick-drift-kick), one force evaluation per step; the dashpot sees the
// half-step velocity, as in most DEM codes. Kernel A drifts into `position` and keeps u_{n+1/2} in velocity_stage;
// kernel B reads those and writes force and velocity.
template <class External>
void DemSolver::step_verlet(const External& external) {
  const double dt = settings_.time_step;
  ParticleView p = particles_.view();
  const index_t s = p.stride;
  const BoxView box = BoxView::from(settings_.box);
  const SpringDashpot law = settings_.contact;
  const auto g = settings_.gravity;

  const auto drift = for_each_reduce<dem_detail::StepReduction>(p.count, [=](index_t i, dem_detail::StepReduction& acc) {
    for (int d = 0; d < 3; ++d) {
      const index_t k = d * s + i;
      p.velocity_stage[k] = p.velocity[k] + 0.5 * dt * (p.force[k] * p.inverse_mass[i] + g[d]);
      p.position[k] += dt * p.velocity_stage[k];
      if (!box.wall[d]) p.position[k] = wrap_periodic(p.position[k], box.lo[d], box.length[d]);
    }
    acc.travel_speed = max_of(acc.travel_speed, dem_detail::norm3(p.velocity_stage, s, i));
  });
  schedule_.displacement_bound += dt * drift.travel_speed;
  ensure_lists(0.0);
  p = particles_.view();
  const ContactView c{p.position, p.velocity_stage, s, p.radius, p.inverse_mass,
                      neighbors_.row_start.data(), neighbors_.partner.data()};
  const auto kick = for_each_reduce<dem_detail::StepReduction>(p.count, [=](index_t i, dem_detail::StepReduction& acc) {
    double f[3];
    acc.overlap = max_of(acc.overlap, contact_force(i, c, law, box, f));
    add_external_force(external, i, p.velocity_stage, s, f, true);
    for (int d = 0; d < 3; ++d) {
      const index_t k = d * s + i;
      p.force[k] = f[d];
      p.velocity[k] = p.velocity_stage[k] + 0.5 * dt * (f[d] * p.inverse_mass[i] + g[d]);
    }
    dem_detail::finish_particle(i, p, box, acc);
  });
  max_speed_ = kick.speed;
  record(kick.kinetic, kick.overlap, kick.speed_per_diameter);
}

template <class External>
void DemSolver::advance_with(std::int64_t steps, const External& external) {
  diagnostics_.clear();
  for (std::int64_t n = 0; n < steps; ++n) {
    ++step;
    time = static_cast<double>(step) * settings_.time_step;
    if (settings_.integrator == Integrator::rk2_midpoint)
      step_rk2(external);
    else
      step_verlet(external);
    ++schedule_.steps_since_sort;
  }
}

}  // namespace fluidbed
