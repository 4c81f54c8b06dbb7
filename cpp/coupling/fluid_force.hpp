// The gas force on one particle, f_inter = V_p div(tau) + f_drag (Eq. 10, drag of Eqs. 11-13),
// from the gas quantities sampled at the particle (FluidSamples) and the particle's velocity at
// the current stage. Plugged into the particle step kernels as their external force.
#pragma once
#include <cmath>

#include "coupling/drag.hpp"
#include "particles/particle_store.hpp"

namespace fluidbed {

// Frozen: hold beta (drag_coefficient_now) from the start of the gas step instead of
// re-evaluating the drag law at every stage (gas.drag_update = "gas_step"): f_drag = beta (u_f -
// u_p) stays exact in u_p; only the weak Re dependence of beta is frozen over the gas step, like
// the gas itself (first order, as the paper's coupling). No transcendental function is then left
// in the particle loop, which the step kernels run as vector lanes (`vectorizable`).
template <bool Frozen>
struct FluidForceOf {
  static constexpr bool active = true;
  static constexpr bool vectorizable = Frozen;
  static constexpr bool frozen_coefficient = Frozen;
  DragModel drag;
  index_t stride;
  const double* radius;
  const double* fluid_velocity;   // 3 components, `stride` apart
  const double* volume_fraction;
  const double* stress_force;
  double* exchange_force;         // accumulates f_inter once per step
  double* drag_coefficient;       // accumulates beta once per step
  double* drag_coefficient_now;   // beta of the latest evaluation, for record()
  const double* mean_diameter;    // local Sauter mean <d> at the particle (polydisperse), else null

  static FluidForceOf of(ParticleStore& p, const DragModel& drag) {
    return {drag, p.count, p.radius.data(), p.fluid.velocity.data(), p.fluid.volume_fraction.data(),
            p.fluid.stress_force.data(), p.fluid.exchange_force.data(), p.fluid.drag_coefficient.data(),
            p.fluid.drag_coefficient_now.data(), p.fluid.polydisperse ? p.fluid.mean_diameter.data() : nullptr};
  }

  // beta of particle i at interstitial slip speed `slip`.
  FLUIDBED_INLINE double beta_of(index_t i, double slip) const {
    const double diameter = 2.0 * radius[i];
    if (mean_diameter == nullptr || !(mean_diameter[i] > 0.0)) return drag.beta(diameter, volume_fraction[i], slip);
    return drag.beta(diameter, volume_fraction[i], slip, mean_diameter[i]);
  }

  // The same law over the store's current arrays (after a migration replaced them).
  FluidForceOf rebound(ParticleStore& p) const { return of(p, drag); }

  FLUIDBED_INLINE void force(index_t i, const double* u, double* f) const {
    const index_t s = stride;
    const double w[3] = {fluid_velocity[i] - u[0], fluid_velocity[s + i] - u[1], fluid_velocity[2 * s + i] - u[2]};
    double beta = drag_coefficient_now[i];
    if constexpr (!Frozen) {
      const double slip = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
      beta = beta_of(i, slip);
      drag_coefficient_now[i] = beta;
    }
    for (int d = 0; d < 3; ++d) f[d] = stress_force[d * s + i] + beta * w[d];
  }

  // beta of every particle at its current velocity (the start of a gas step).
  void freeze(const double* velocity) const {
    const FluidForceOf self = *this;
    for_each(stride, [=](index_t i) {
      const index_t s = self.stride;
      double w2 = 0.0;
      for (int d = 0; d < 3; ++d) {
        const double w = self.fluid_velocity[d * s + i] - velocity[d * s + i];
        w2 += w * w;
      }
      self.drag_coefficient_now[i] = self.beta_of(i, std::sqrt(w2));
    });
  }

  FLUIDBED_INLINE void record(index_t i, const double* f) const {
    for (int d = 0; d < 3; ++d) exchange_force[d * stride + i] += f[d];
    drag_coefficient[i] += drag_coefficient_now[i];
  }
};

using FluidForce = FluidForceOf<false>;        // the drag law at every stage
using FrozenFluidForce = FluidForceOf<true>;   // beta held over the gas step

}  // namespace fluidbed
