// Collision force on one particle (Eq. 16): sum of the spring-dashpot forces from its listed
// partners, plus the walls, which act as partners of infinite mass and zero radius (§2.4).
// A pure function of plain views, callable from any kernel (CPU loop now, device lambda later).
#pragma once
#include <cmath>
#include <cstdint>

#include "core/parallel.hpp"
#include "particles/contact_law.hpp"
#include "particles/periodic_box.hpp"

namespace fluidbed {

struct ContactView {
  const double* position;  // component-major, `stride` apart
  const double* velocity;
  index_t stride;
  const double* radius;
  const double* inverse_mass;
  const std::int32_t* row_start;
  const std::int32_t* partner;
};

// Writes the force on i into f[3]; returns the largest spring compression delta of Eq. 14
// (the overlap measured from the force range: r_a + r_b + lambda - d_ab) divided by the
// contact diameter (r_a + r_b for a pair, 2 r for a wall), or 0 without contact.
FLUIDBED_INLINE double contact_force(index_t i, const ContactView& p, const SpringDashpot& law,
                            const BoxView& box, double f[3]) {
  const index_t s = p.stride;
  const double xi = p.position[i], yi = p.position[s + i], zi = p.position[2 * s + i];
  const double ui = p.velocity[i], vi = p.velocity[s + i], wi = p.velocity[2 * s + i];
  const double ri = p.radius[i], inv_mi = p.inverse_mass[i];
  double fx = 0.0, fy = 0.0, fz = 0.0, max_overlap = 0.0;
  for (std::int32_t m = p.row_start[i]; m < p.row_start[i + 1]; ++m) {
    const std::int32_t j = p.partner[m];
    const double dx = box.separation(0, xi, p.position[j]);
    const double dy = box.separation(1, yi, p.position[s + j]);
    const double dz = box.separation(2, zi, p.position[2 * s + j]);
    const double contact = ri + p.radius[j];
    const double range = contact + law.force_range;
    const double d2 = dx * dx + dy * dy + dz * dz;
    if (d2 >= range * range || d2 == 0.0) continue;
    const double d = std::sqrt(d2);
    const double inv_d = 1.0 / d;
    const double nx = dx * inv_d, ny = dy * inv_d, nz = dz * inv_d;  // from j towards i
    const double vn = (ui - p.velocity[j]) * nx + (vi - p.velocity[s + j]) * ny +
                      (wi - p.velocity[2 * s + j]) * nz;
    const double magnitude =
        law.uniform_mass ? law.normal_force_with(range - d, vn, law.pair_damping)
                         : law.normal_force(range - d, vn, 1.0 / (inv_mi + p.inverse_mass[j]));
    fx += magnitude * nx;
    fy += magnitude * ny;
    fz += magnitude * nz;
    max_overlap = max_of(max_overlap, (range - d) / contact);
  }
  double acc[3] = {fx, fy, fz};
  const double coord[3] = {xi, yi, zi};
  const double vel[3] = {ui, vi, wi};
  const double wall_eta = law.uniform_mass ? law.wall_damping : law.damping_factor * std::sqrt(law.stiffness / inv_mi);
  for (int d = 0; d < 3; ++d) {
    if (!box.wall[d]) continue;
    const double range = ri + law.force_range;
    const double gap_lo = coord[d] - box.lo[d];
    if (gap_lo < range) {
      acc[d] += law.normal_force_with(range - gap_lo, vel[d], wall_eta);
      max_overlap = max_of(max_overlap, (range - gap_lo) / (2.0 * ri));
    }
    const double gap_hi = box.hi[d] - coord[d];
    if (gap_hi < range) {
      acc[d] -= law.normal_force_with(range - gap_hi, -vel[d], wall_eta);
      max_overlap = max_of(max_overlap, (range - gap_hi) / (2.0 * ri));
    }
  }
  f[0] = acc[0];
  f[1] = acc[1];
  f[2] = acc[2];
  return max_overlap;
}

}  // namespace fluidbed
