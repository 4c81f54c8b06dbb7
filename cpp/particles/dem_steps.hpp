// The step kernels of DemSolver, templated on the external force law so that the coupling's
// drag is evaluated inside the same fused loops (no extra pass, no virtual call).
#pragma once
#include <array>
#include <cmath>

#include "core/reduce.hpp"
#include "particles/contact_sweep.hpp"

namespace fluidbed {

namespace dem_detail {

// Squared speeds are reduced and the square roots taken once per step.
struct StepReduction {
  double kinetic = 0.0;            // sum of v^2 (uniform mass) or m v^2
  double overlap = 0.0;
  double travel_speed2 = 0.0;      // max |velocity that moved the particle this step - frame|^2
  double speed2 = 0.0;             // max |v|^2 at the end of the step
  double frame_speed2 = 0.0;       // max |v - frame velocity|^2 at the end of the step (rk2)
  double speed2_per_diameter2 = 0.0;  // max (|v| / d_p)^2, for CFL_p (Eq. 20); polydisperse only
  void merge(const StepReduction& o) {
    kinetic += o.kinetic;
    overlap = max_of(overlap, o.overlap);
    travel_speed2 = max_of(travel_speed2, o.travel_speed2);
    speed2 = max_of(speed2, o.speed2);
    frame_speed2 = max_of(frame_speed2, o.frame_speed2);
    speed2_per_diameter2 = max_of(speed2_per_diameter2, o.speed2_per_diameter2);
  }
};

FLUIDBED_INLINE double norm2(const double* a, index_t s, index_t i) {
  return a[i] * a[i] + a[s + i] * a[s + i] + a[2 * s + i] * a[2 * s + i];
}

// |a_i - c|^2: a speed in the neighbour lists' frame (ListSchedule).
FLUIDBED_INLINE double relative_norm2(const double* a, index_t s, index_t i, const std::array<double, 3>& c) {
  const double x = a[i] - c[0], y = a[s + i] - c[1], z = a[2 * s + i] - c[2];
  return x * x + y * y + z * z;
}

// End-of-step bookkeeping for particle i: kinetic energy and speeds. With one mass and one
// diameter for all particles (the paper's beds) no division is needed per particle.
// v2 = |v_i|^2 at the end of the step.
FLUIDBED_INLINE void finish_particle(index_t i, double v2, const ParticleView& p, const Uniformity& same,
                                     StepReduction& acc) {
  acc.kinetic += same.mass ? v2 : v2 / p.inverse_mass[i];
  acc.speed2 = max_of(acc.speed2, v2);
  if (!same.diameter) acc.speed2_per_diameter2 = max_of(acc.speed2_per_diameter2, v2 / (4.0 * p.radius[i] * p.radius[i]));
}

// a b + c rounded once where the machine has FMA, else twice; spelled out so that the fused and
// the separate Verlet kernels round identically (left to itself, the compiler contracts each
// loop its own way, and restarts would no longer be bit-for-bit).
FLUIDBED_INLINE double multiply_add(double a, double b, double c) {
#ifdef __FMA__
  return std::fma(a, b, c);
#else
  return a * b + c;
#endif
}

// A Verlet half kick of one component, u + dt/2 a, and the acceleration f / m + g.
FLUIDBED_INLINE double half_kick(double u, double acceleration, double dt) {
  return multiply_add(0.5 * dt, acceleration, u);
}
FLUIDBED_INLINE double acceleration_of(double force, double inverse_mass, double gravity) {
  return multiply_add(force, inverse_mass, gravity);
}

// A batch's per-particle speeds, written by the vector loop and reduced after it in particle
// order (the sums then do not depend on the vector width).
struct LaneSpeeds {
  double travel2[sweep_batch], frame2[sweep_batch], v2[sweep_batch];
  void reduce_into(StepReduction& into, index_t first, int n, bool travel, bool frame, const ParticleView& p,
                   const Uniformity& same) const {
    StepReduction acc = into;  // a local copy: its sums stay in registers, not in memory the stores may alias
    for (int k = 0; k < n; ++k) {
      if (!p.owned(first + k)) continue;  // a ghost: its owner counts it
      if (travel) acc.travel_speed2 = max_of(acc.travel_speed2, travel2[k]);
      if (frame) acc.frame_speed2 = max_of(acc.frame_speed2, frame2[k]);
      finish_particle(first + k, v2[k], p, same, acc);
    }
    into = acc;
  }
};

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
// stage is one sweep: it reads one pair of arrays and writes the other. The sweeps leave their
// accumulator (force) zeroed, so only the first step of an advance() clears it, and only the
// last one stores the force there.
// The external force law over the store as it now is: a list build on several ranks replaces
// the store (migration), so a law holding its arrays must be rebound after it.
template <class External>
External rebound(const External& external, ParticleStore& particles) {
  if constexpr (External::active)
    return external.rebound(particles);
  else
    return external;
}

template <class External>
void DemSolver::step_rk2(const External& given, bool first_of_advance, bool last_of_advance) {
  const double dt = settings_.time_step;
  // At the start of a step the stages are dead, and force is zero or about to be cleared.
  PermuteSkip dead;
  dead.stages_dead = dead.force_dead_or_zero = true;
  ensure_lists(0.5 * dt * lookahead_speed_, &particles_.velocity, dead);
  exchange_->refresh(particles_, {&particles_.position, &particles_.velocity});
  const External external = rebound(given, particles_);
  ParticleView p = particles_.view();
  const auto frame = schedule_.frame_velocity;
  const index_t s = p.stride;
  const BoxView box = block_.view();
  const SpringDashpot law = settings_.contact;
  const auto g = settings_.gravity;
  const Uniformity same = uniformity_;
  const PairView now{p.position, p.velocity, s, p.radius, p.inverse_mass, common_radius()};
  const PairView half{p.position_stage, p.velocity_stage, s, p.radius, p.inverse_mass, common_radius()};
  using Reduction = dem_detail::StepReduction;

  constexpr bool simd = External::vectorizable;
  const auto first = sweep_contacts<Reduction>(now, neighbors_, law, box, p.force, cross_value_, first_of_advance,
                                               [=](index_t i0, int n, const ForceBatch& fb, Reduction&) {
    for_batch<simd>(n, [&](int lane) {
      const index_t i = i0 + lane;
      double f[3] = {fb.f[0][lane], fb.f[1][lane], fb.f[2][lane]};
      add_external_force(external, i, p.velocity, s, f, false);
      for (int d = 0; d < 3; ++d) {
        const index_t k = d * s + i;
        p.position_stage[k] = p.position[k] + 0.5 * dt * p.velocity[k];
        p.velocity_stage[k] = p.velocity[k] + 0.5 * dt * (f[d] * p.inverse_mass[i] + g[d]);
      }
    });
  });
  exchange_->refresh(particles_, {&particles_.position_stage, &particles_.velocity_stage});
  auto second = sweep_contacts<Reduction>(half, neighbors_, law, box, p.force, cross_value_, false,
                                          [=](index_t i0, int n, const ForceBatch& fb, Reduction& acc) {
    dem_detail::LaneSpeeds lanes;
    ForceBatch total;  // collision and external force, stored after the vector loop
    for_batch<simd>(n, [&](int lane) {
      const index_t i = i0 + lane;
      double f[3] = {fb.f[0][lane], fb.f[1][lane], fb.f[2][lane]};
      add_external_force(external, i, p.velocity_stage, s, f, true);
      for (int d = 0; d < 3; ++d) {
        const index_t k = d * s + i;
        total.f[d][lane] = f[d];
        p.position[k] += dt * p.velocity_stage[k];
        p.velocity[k] += dt * (f[d] * p.inverse_mass[i] + g[d]);
      }
      lanes.travel2[lane] = dem_detail::relative_norm2(p.velocity_stage, s, i, frame);
      lanes.frame2[lane] = dem_detail::relative_norm2(p.velocity, s, i, frame);
      lanes.v2[lane] = dem_detail::norm2(p.velocity, s, i);
    });
    if (last_of_advance) total.store(p.force, s, i0, n);  // out of the vector loop, which a conditional store would keep scalar
    lanes.reduce_into(acc, i0, n, true, true, p, same);
  });
  second.overlap = first.overlap;
  reduce_across_ranks(second);
  schedule_.displacement_bound += dt * std::sqrt(second.travel_speed2);
  finish_step(second);
}

// Velocity Verlet (kick-drift-kick), one force evaluation per step; the dashpot sees the
// half-step velocity, as in most DEM codes. The drift kernel moves `position` and keeps
// u_{n+1/2} in velocity_stage (clearing force for the sweep); the sweep reads those, completes
// the kick into velocity and, within one advance(), drifts each particle for the next step as
// soon as its force is known (nothing later in the sweep reads it, contact_sweep.hpp). That
// saves a pass over the particles per step; the arithmetic is the same as the separate kernels,
// which the first step of each advance() uses, and the last step stores force instead.
// Between the first and last steps of an advance() nothing reads `velocity` (the dashpot and
// the drag see u_{n+1/2}), so only the last step stores u_{n+1}: one array less per step.
template <class External>
void DemSolver::step_verlet(const External& given, bool drifted, bool drift_next) {
  const double dt = settings_.time_step;
  ParticleView p = particles_.view();
  index_t s = p.stride;
  const BoxView box = block_.view();
  const SpringDashpot law = settings_.contact;
  const auto g = settings_.gravity;
  const Uniformity same = uniformity_;
  using Reduction = dem_detail::StepReduction;
  auto frame = schedule_.frame_velocity;

  if (!drifted)
    pending_travel2_ = for_each_reduce<Reduction>(p.count, [=](index_t i, Reduction& acc) {
      for (int d = 0; d < 3; ++d) {
        const index_t k = d * s + i;
        p.velocity_stage[k] = dem_detail::half_kick(p.velocity[k], dem_detail::acceleration_of(p.force[k], p.inverse_mass[i], g[d]), dt);
        p.position[k] = dem_detail::multiply_add(dt, p.velocity_stage[k], p.position[k]);
        p.force[k] = 0.0;  // the sweep accumulates into it
      }
      if (p.owned(i)) acc.travel_speed2 = max_of(acc.travel_speed2, dem_detail::relative_norm2(p.velocity_stage, s, i, frame));
    }).travel_speed2;
  if (!drifted) exchange_->max_all(&pending_travel2_, 1);
  schedule_.displacement_bound += dt * std::sqrt(pending_travel2_);
  // After the drift, force is zero and u_n is dead (u_{n+1} is written from velocity_stage).
  PermuteSkip dead;
  dead.velocity_dead = dead.force_dead_or_zero = true;
  ensure_lists(0.0, &particles_.velocity_stage, dead);  // the frame from u_{n+1/2}
  exchange_->refresh(particles_, {&particles_.position, &particles_.velocity_stage});
  p = particles_.view();  // a redistribution may have resized the store
  s = p.stride;
  const External external = rebound(given, particles_);
  frame = schedule_.frame_velocity;
  const PairView c{p.position, p.velocity_stage, s, p.radius, p.inverse_mass, common_radius()};
  constexpr bool simd = External::vectorizable;
  auto kick = sweep_contacts<Reduction>(c, neighbors_, law, box, p.force, cross_value_, false,
                                        [=](index_t i0, int n, const ForceBatch& fb, Reduction& acc) {
    dem_detail::LaneSpeeds lanes;
    // The kick to u_{n+1} of each particle of the batch, then complete(k, u, acceleration, f_d)
    // for each component (k = d * s + i): the next drift, or the stores of the last step.
    auto kick_batch = [&](auto&& complete) {
      for_batch<simd>(n, [&](int lane) {
        const index_t i = i0 + lane;
        double f[3] = {fb.f[0][lane], fb.f[1][lane], fb.f[2][lane]};
        add_external_force(external, i, p.velocity_stage, s, f, true);
        double v2 = 0.0;
        for (int d = 0; d < 3; ++d) {
          const index_t k = d * s + i;
          const double acceleration = dem_detail::acceleration_of(f[d], p.inverse_mass[i], g[d]);
          const double u = dem_detail::half_kick(p.velocity_stage[k], acceleration, dt);
          v2 += u * u;
          complete(k, u, acceleration, f[d]);
        }
        lanes.v2[lane] = v2;
        lanes.travel2[lane] = dem_detail::relative_norm2(p.velocity_stage, s, i, frame);  // used after a drift
      });
    };
    if (drift_next)
      kick_batch([&](index_t k, double u, double acceleration, double) {
        p.velocity_stage[k] = dem_detail::half_kick(u, acceleration, dt);
        p.position[k] = dem_detail::multiply_add(dt, p.velocity_stage[k], p.position[k]);
      });
    else
      kick_batch([&](index_t k, double u, double, double force) {
        p.velocity[k] = u;
        p.force[k] = force;
      });
    lanes.reduce_into(acc, i0, n, drift_next, false, p, same);
  });
  reduce_across_ranks(kick);
  pending_travel2_ = kick.travel_speed2;  // the fused drift's travel counts at the next step
  finish_step(kick);
}

template <class External>
void DemSolver::advance_with(std::int64_t steps, const External& external, bool append) {
  if (!append) diagnostics_.clear();
  const std::size_t first_record = diagnostics_.kinetic_energy.size();
  // A failed step ends the run: its state (Verlet's fused drift included) is not continued.
  for (std::int64_t n = 0; n < steps && health_.ok(); ++n) {
    ++step;
    time = static_cast<double>(step) * settings_.time_step;
    if (frictional() && settings_.integrator == Integrator::rk2_midpoint)
      step_frictional_rk2(external);
    else if (frictional())
      step_frictional_verlet(external, n > 0, n + 1 < steps);
    else if (settings_.integrator == Integrator::rk2_midpoint)
      step_rk2(external, n == 0, n + 1 == steps);
    else
      step_verlet(external, n > 0, n + 1 < steps);
    ++schedule_.steps_since_sort;
  }
  auto& energy = diagnostics_.kinetic_energy;
  exchange_->sum_all(energy.data() + first_record, static_cast<int>(energy.size() - first_record));
}

}  // namespace fluidbed
