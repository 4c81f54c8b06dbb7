// Soft-sphere normal spring-dashpot contact (paper Eqs. 14-15). One small evaluator, so that a
// tangential (friction) law can later be added beside it without touching the loops.
#pragma once
#include <cmath>

#include "core/parallel.hpp"

namespace fluidbed {

struct SpringDashpot {
  double stiffness;       // k [N/m]
  double damping_factor;  // -2 ln e / sqrt(pi^2 + ln^2 e): eta = damping_factor sqrt(m_ab k), Eq. 15
  double force_range;     // lambda [m]: contact force acts once d_ab < r_a + r_b + lambda
  // When every particle has the same mass, eta of Eq. 15 is one number for all pairs and one for
  // all wall contacts: the kernels then skip a square root and a division per contact.
  bool uniform_mass = false;
  double pair_damping = 0.0;  // eta for two particles of the common mass
  double wall_damping = 0.0;  // eta for a particle against a wall (m_ab = m_p)

  void set_uniform_mass(double mass) {
    uniform_mass = true;
    pair_damping = damping_factor * std::sqrt(0.5 * mass * stiffness);
    wall_damping = damping_factor * std::sqrt(mass * stiffness);
  }

  static double damping_factor_for(double restitution) {
    const double log_e = std::log(restitution);
    return -2.0 * log_e / std::sqrt(M_PI * M_PI + log_e * log_e);
  }

  // Normal force magnitude on a (positive pushes a away from b), Eq. 14, with the effective
  // overlap delta = r_a + r_b + lambda - d_ab > 0 and the normal approach velocity
  // vn = (u_a - u_b) . n (negative when approaching). The dashpot may pull at the end of a
  // contact, as the linear model requires for the restitution of Eq. 15 to hold.
  FLUIDBED_INLINE double normal_force(double delta, double normal_velocity, double reduced_mass) const {
    return normal_force_with(delta, normal_velocity, damping_factor * std::sqrt(reduced_mass * stiffness));
  }
  FLUIDBED_INLINE double normal_force_with(double delta, double normal_velocity, double eta) const {
    return stiffness * delta - eta * normal_velocity;
  }
};

}  // namespace fluidbed
