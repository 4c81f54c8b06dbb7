// The step kernels of DemSolver with frictional contacts and rotation (frictional_contacts.hpp):
// the same two integrators as dem_steps.hpp, each stage one sweep (frictional_sweep.hpp), with the angular
// velocity advanced beside the velocity (I = 2/5 m r^2) and each tangential spring beside the
// positions (d xi / dt = v_t):
//   midpoint: xi_{1/2} = xi_n + dt/2 v_t(n), xi_{n+1} = xi_n + dt v_t(1/2), the forces of each
//             stage from that stage's springs;
//   Verlet:   xi_{n+1} = xi_n + dt v_t(x_{n+1}, u_{n+1/2}, w_{n+1/2}), the force from xi_{n+1}
//             (the half-step velocities, as for the dashpot).
// Each evaluation turns the spring into the current tangent plane and limits it to Coulomb's
// bound first.
#pragma once
#include <cmath>

#include "particles/frictional_sweep.hpp"

namespace fluidbed {

namespace dem_detail {

// The end-of-step bookkeeping of a rotating particle: the kinetic energy counts the spin,
// (m v^2 + I w^2) / m = v^2 + 2/5 r^2 w^2 per unit mass.
// v2 = |u|^2, w2 = |w|^2 at the end of the step.
FLUIDBED_INLINE void finish_rotating(index_t i, double v2, double w2, const ParticleView& p, const Uniformity& same,
                                     StepReduction& acc) {
  if (!p.owned(i)) return;  // a ghost's partial forces: its owner counts it
  const double spin = 0.4 * p.radius[i] * p.radius[i] * w2;
  acc.kinetic += same.mass ? v2 + spin : (v2 + spin) / p.inverse_mass[i];
  acc.speed2 = max_of(acc.speed2, v2);
  if (!same.diameter) acc.speed2_per_diameter2 = max_of(acc.speed2_per_diameter2, v2 / (4.0 * p.radius[i] * p.radius[i]));
}

// A batch's per-particle speeds and spins, written by the vector loop and reduced after it in
// particle order (the sums then do not depend on the vector width).
struct RotatingLanes {
  double travel2[sweep_batch], frame2[sweep_batch], v2[sweep_batch], w2[sweep_batch];
  void reduce_into(StepReduction& into, index_t first, int n, bool travel, bool frame, const ParticleView& p,
                   const Uniformity& same) const {
    StepReduction acc = into;  // a local copy: its sums stay in registers, not in memory the stores may alias
    for (int k = 0; k < n; ++k) {
      if (p.owned(first + k)) {  // a ghost: its owner counts it
        if (travel) acc.travel_speed2 = max_of(acc.travel_speed2, travel2[k]);
        if (frame) acc.frame_speed2 = max_of(acc.frame_speed2, frame2[k]);
      }
      finish_rotating(first + k, v2[k], w2[k], p, same, acc);
    }
    into = acc;
  }
};

}  // namespace dem_detail

template <class External>
void DemSolver::step_frictional_rk2(const External& given) {
  const double dt = settings_.time_step;
  PermuteSkip dead;
  dead.stages_dead = dead.force_dead_or_zero = true;
  ensure_lists(0.5 * dt * lookahead_speed_, &particles_.velocity, dead);
  exchange_->refresh(particles_, {&particles_.position, &particles_.velocity, &particles_.angular_velocity});
  const External external = rebound(given, particles_);
  const ParticleView p = particles_.view();
  const index_t s = p.stride;
  const BoxView box = block_.view();
  const FrictionalLaws laws = frictional_laws();
  const auto g = settings_.gravity;
  const auto frame = schedule_.frame_velocity;
  const Uniformity same = uniformity_;
  const SpringSet shear = shear_springs(), roll = rolling_springs();
  using Reduction = dem_detail::StepReduction;

  const ShearPass first = ShearPass::midpoint_first(dt);
  const RotatingView now{p.wall_contacts, p.position, p.velocity, p.angular_velocity, p.radius, p.inverse_mass, s, common_radius()};
  constexpr bool simd = External::vectorizable;
  const ContactReduction contacts = sweep_frictional<ContactReduction>(
      now, neighbors_, history_, laws, box, first, shear, roll, partner_sums(), cross_value_,
      [=](index_t i0, int n, const TorqueBatch& batch, ContactReduction&) {
        for_batch<simd>(n, [&](int lane) {
          const index_t i = i0 + lane;
          double f[3] = {batch.f[0][lane], batch.f[1][lane], batch.f[2][lane]};
          add_external_force(external, i, p.velocity, s, f, false);
          const double inverse_i = inverse_inertia(p.inverse_mass[i], p.radius[i]);
          for (int d = 0; d < 3; ++d) {
            const index_t k = d * s + i;
            p.position_stage[k] = p.position[k] + 0.5 * dt * p.velocity[k];
            p.velocity_stage[k] = p.velocity[k] + 0.5 * dt * (f[d] * p.inverse_mass[i] + g[d]);
            p.angular_velocity_stage[k] = p.angular_velocity[k] + 0.5 * dt * batch.torque[d][lane] * inverse_i;
          }
        });
      });

  exchange_->refresh(particles_, {&particles_.position_stage, &particles_.velocity_stage, &particles_.angular_velocity_stage});
  const ShearPass second = ShearPass::midpoint_second(dt);
  const RotatingView half{p.wall_contacts, p.position_stage, p.velocity_stage, p.angular_velocity_stage, p.radius, p.inverse_mass, s, common_radius()};
  Reduction r = sweep_frictional<Reduction>(
      half, neighbors_, history_, laws, box, second, shear, roll, partner_sums(), cross_value_,
      [=](index_t i0, int n, const TorqueBatch& batch, Reduction& acc) {
        dem_detail::RotatingLanes lanes;
        for_batch<simd>(n, [&](int lane) {
          const index_t i = i0 + lane;
          double f[3] = {batch.f[0][lane], batch.f[1][lane], batch.f[2][lane]};
          add_external_force(external, i, p.velocity_stage, s, f, true);
          const double inverse_i = inverse_inertia(p.inverse_mass[i], p.radius[i]);
          for (int d = 0; d < 3; ++d) {
            const index_t k = d * s + i;
            p.force[k] = f[d];
            p.torque[k] = batch.torque[d][lane];
            p.position[k] += dt * p.velocity_stage[k];
            p.velocity[k] += dt * (f[d] * p.inverse_mass[i] + g[d]);
            p.angular_velocity[k] += dt * batch.torque[d][lane] * inverse_i;
          }
          lanes.travel2[lane] = dem_detail::relative_norm2(p.velocity_stage, s, i, frame);
          lanes.frame2[lane] = dem_detail::relative_norm2(p.velocity, s, i, frame);
          lanes.v2[lane] = dem_detail::norm2(p.velocity, s, i);
          lanes.w2[lane] = dem_detail::norm2(p.angular_velocity, s, i);
        });
        lanes.reduce_into(acc, i0, n, true, true, p, same);
      });
  r.overlap = contacts.overlap;  // at the step's start, as the frictionless step
  reduce_across_ranks(r);
  schedule_.displacement_bound += dt * std::sqrt(r.travel_speed2);
  finish_step(r);
}

// As step_verlet: within one advance() each particle's next drift is done in the kick's pass,
// as soon as its force is known (drifted: this step's was; drift_next: do the next one), with
// the arithmetic of the separate drift, and only the last step stores u_{n+1}, the force and
// the torque.
template <class External>
void DemSolver::step_frictional_verlet(const External& given, bool drifted, bool drift_next) {
  const double dt = settings_.time_step;
  ParticleView p = particles_.view();
  const auto g = settings_.gravity;
  auto frame = schedule_.frame_velocity;
  using Reduction = dem_detail::StepReduction;
  if (!drifted)
    pending_travel2_ = for_each_reduce<Reduction>(p.count, [=](index_t i, Reduction& acc) {
      const index_t s = p.stride;
      const double inverse_i = inverse_inertia(p.inverse_mass[i], p.radius[i]);
      for (int d = 0; d < 3; ++d) {
        const index_t k = d * s + i;
        p.velocity_stage[k] = dem_detail::half_kick(p.velocity[k], dem_detail::acceleration_of(p.force[k], p.inverse_mass[i], g[d]), dt);
        p.angular_velocity_stage[k] = dem_detail::half_kick(p.angular_velocity[k], p.torque[k] * inverse_i, dt);
        p.position[k] = dem_detail::multiply_add(dt, p.velocity_stage[k], p.position[k]);
      }
      if (p.owned(i)) acc.travel_speed2 = max_of(acc.travel_speed2, dem_detail::relative_norm2(p.velocity_stage, s, i, frame));
    }).travel_speed2;
  if (!drifted) exchange_->max_all(&pending_travel2_, 1);
  schedule_.displacement_bound += dt * std::sqrt(pending_travel2_);
  PermuteSkip dead;
  dead.velocity_dead = dead.force_dead_or_zero = true;
  ensure_lists(0.0, &particles_.velocity_stage, dead);
  exchange_->refresh(particles_, {&particles_.position, &particles_.velocity_stage, &particles_.angular_velocity_stage});
  const External external = rebound(given, particles_);
  p = particles_.view();
  frame = schedule_.frame_velocity;
  const index_t s = p.stride;
  const BoxView box = block_.view();
  const FrictionalLaws laws = frictional_laws();
  const Uniformity same = uniformity_;
  const SpringSet shear = shear_springs(), roll = rolling_springs();
  const ShearPass pass = ShearPass::verlet(dt);
  const RotatingView kicked{p.wall_contacts, p.position, p.velocity_stage, p.angular_velocity_stage, p.radius, p.inverse_mass, s, common_radius()};
  constexpr bool simd = External::vectorizable;
  Reduction r = sweep_frictional<Reduction>(
      kicked, neighbors_, history_, laws, box, pass, shear, roll, partner_sums(), cross_value_,
      [=](index_t i0, int n, const TorqueBatch& batch, Reduction& acc) {
        dem_detail::RotatingLanes lanes;
        // The kick to u_{n+1}, w_{n+1} of each particle of the batch, then complete(k, u, w, a, alpha,
        // f_d, torque_d) for each component (k = d * s + i): the next drift, or the stores of the
        // last step (two loops, so that neither holds a branch and both run as vector lanes).
        auto kick_batch = [&](auto&& complete) {
          for_batch<simd>(n, [&](int lane) {
            const index_t i = i0 + lane;
            double f[3] = {batch.f[0][lane], batch.f[1][lane], batch.f[2][lane]}, v2 = 0.0, w2 = 0.0;
            add_external_force(external, i, p.velocity_stage, s, f, true);
            const double inverse_i = inverse_inertia(p.inverse_mass[i], p.radius[i]);
            for (int d = 0; d < 3; ++d) {
              const index_t k = d * s + i;
              const double acceleration = dem_detail::acceleration_of(f[d], p.inverse_mass[i], g[d]);
              const double angular_acceleration = batch.torque[d][lane] * inverse_i;
              const double u = dem_detail::half_kick(p.velocity_stage[k], acceleration, dt);
              const double w = dem_detail::half_kick(p.angular_velocity_stage[k], angular_acceleration, dt);
              v2 += u * u;
              w2 += w * w;
              complete(k, u, w, acceleration, angular_acceleration, f[d], batch.torque[d][lane]);
            }
            lanes.v2[lane] = v2;
            lanes.w2[lane] = w2;
            lanes.travel2[lane] = dem_detail::relative_norm2(p.velocity_stage, s, i, frame);  // used after a drift
          });
        };
        if (drift_next)
          kick_batch([&](index_t k, double u, double w, double acceleration, double angular_acceleration, double, double) {
            p.velocity_stage[k] = dem_detail::half_kick(u, acceleration, dt);
            p.angular_velocity_stage[k] = dem_detail::half_kick(w, angular_acceleration, dt);
            p.position[k] = dem_detail::multiply_add(dt, p.velocity_stage[k], p.position[k]);
          });
        else
          kick_batch([&](index_t k, double u, double w, double, double, double force, double torque) {
            p.velocity[k] = u;
            p.angular_velocity[k] = w;
            p.force[k] = force;
            p.torque[k] = torque;
          });
        lanes.reduce_into(acc, i0, n, drift_next, false, p, same);
      });
  reduce_across_ranks(r);
  pending_travel2_ = r.travel_speed2;  // the fused drift's travel counts at the next step
  finish_step(r);
}

}  // namespace fluidbed
