// Hertz-Mindlin contact (the non-linear law most DEM users know from the peer codes): the
// normal force of Hertz, F_n = 4/3 E* sqrt(R* delta) delta, the no-slip tangential stiffness
// of Mindlin, S_t = 8 G* sqrt(R* delta), and dashpots on both whose damping follows the contact
// stiffness, eta = 2 sqrt(5/6) |beta| sqrt(S m*), with S_n = 2 E* sqrt(R* delta) and
// beta = ln e / sqrt(ln^2 e + pi^2) (Tsuji et al. 1992, as written in the EDEM and LIGGGHTS
// documentation). The Coulomb limit and the rolling law are those of the linear model.
//
// Bodies of one material: E* = E / (2 (1 - nu^2)), G* = E / (4 (2 - nu) (1 + nu)), and a wall
// is taken as a body of the same material (E*, G* as for two particles, R* = r, m* = m).
#pragma once
#include <cmath>

#include "core/parallel.hpp"

namespace fluidbed {

struct HertzMindlin {
  double effective_young = 0.0;  // E* [Pa]
  double effective_shear = 0.0;  // G* [Pa]
  double damping = 0.0;          // 2 sqrt(5/6) |beta|

  static HertzMindlin of(double young_modulus, double poisson_ratio, double restitution) {
    const double log_e = std::log(restitution);
    const double beta = std::fabs(log_e) / std::sqrt(log_e * log_e + M_PI * M_PI);
    return {young_modulus / (2.0 * (1.0 - poisson_ratio * poisson_ratio)),
            young_modulus / (4.0 * (2.0 - poisson_ratio) * (1.0 + poisson_ratio)), 2.0 * std::sqrt(5.0 / 6.0) * beta};
  }
};

// What a contact law gives the kernels for one contact: the normal force magnitude (positive
// pushes a away from b), the tangential spring's stiffness and dashpot, and the normal
// stiffness the rolling spring scales with.
struct ContactResponse {
  double normal_force, tangential_stiffness, tangential_damping, normal_stiffness;
};

// Hertz-Mindlin at compression delta (> 0), normal velocity vn (negative approaching).
FLUIDBED_INLINE ContactResponse hertz_mindlin_response(const HertzMindlin& law, double delta, double vn,
                                                       double effective_radius, double reduced_mass) {
  const double contact_radius = std::sqrt(effective_radius * delta);  // a = sqrt(R* delta)
  const double normal_stiffness = 2.0 * law.effective_young * contact_radius;  // S_n = dF_n / d delta
  const double tangential_stiffness = 8.0 * law.effective_shear * contact_radius;
  const double normal_force = 2.0 / 3.0 * normal_stiffness * delta -
                              law.damping * std::sqrt(normal_stiffness * reduced_mass) * vn;
  return {normal_force, tangential_stiffness, law.damping * std::sqrt(tangential_stiffness * reduced_mass),
          normal_stiffness};
}

}  // namespace fluidbed
