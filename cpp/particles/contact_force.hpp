// Collision forces (Eq. 16): the spring-dashpot force of one listed pair, and of the walls,
// which act as partners of infinite mass and zero radius (§2.4). Pure functions of plain
// views, callable from any kernel (CPU loop now, device lambda later).
#pragma once
#include <cmath>
#include <cstdint>

#include "core/parallel.hpp"
#include "particles/contact_law.hpp"
#include "particles/periodic_box.hpp"

namespace fluidbed {

// The particle arrays a force evaluation reads (component-major, `stride` apart).
// With common_radius > 0, every particle has that radius and one mass (the paper's beds): the
// kernels built for that case (Mono = true) read neither array, and take the damping from the
// law's uniform-mass constants.
struct PairView {
  const double* position;
  const double* velocity;
  index_t stride;
  const double* radius;
  const double* inverse_mass;
  double common_radius = 0.0;
  bool monodisperse() const { return common_radius > 0.0; }
};

// One particle's state, loaded once per row.
struct ContactBody {
  double x[3], u[3], radius, inverse_mass;
  template <bool Mono>
  FLUIDBED_INLINE static ContactBody load(const PairView& p, index_t i) {
    const index_t s = p.stride;
    return {{p.position[i], p.position[s + i], p.position[2 * s + i]},
            {p.velocity[i], p.velocity[s + i], p.velocity[2 * s + i]},
            Mono ? p.common_radius : p.radius[i],
            Mono ? 0.0 : p.inverse_mass[i]};
  }
};

// Force on a from partner j seen through image `code` (Eq. 14-15) into c[3]; false when the
// pair is outside the force range (c untouched). `overlap` is raised to the spring compression
// delta = r_a + r_b + lambda - d_ab divided by the contact diameter r_a + r_b; with one radius
// (Mono) to delta alone, and the sweep divides the maximum once (the same number, since
// rounding preserves order).
template <bool Mono>
FLUIDBED_INLINE bool pair_force(const ContactBody& a, std::int32_t j, std::uint8_t code, const PairView& p,
                                const SpringDashpot& law, const BoxView& box, double c[3], double& overlap) {
  const index_t s = p.stride;
  double dx = a.x[0] - p.position[j], dy = a.x[1] - p.position[s + j], dz = a.x[2] - p.position[2 * s + j];
  if (code != same_image) {
    dx -= box.image_shift[code][0];
    dy -= box.image_shift[code][1];
    dz -= box.image_shift[code][2];
  }
  const double contact = a.radius + (Mono ? a.radius : p.radius[j]);
  const double range = contact + law.force_range;
  const double d2 = dx * dx + dy * dy + dz * dz;
  if (d2 >= range * range || d2 == 0.0) return false;
  const double d = std::sqrt(d2);
  const double inv_d = 1.0 / d;
  const double nx = dx * inv_d, ny = dy * inv_d, nz = dz * inv_d;  // from j towards a
  const double vn = (a.u[0] - p.velocity[j]) * nx + (a.u[1] - p.velocity[s + j]) * ny +
                    (a.u[2] - p.velocity[2 * s + j]) * nz;
  const double magnitude =
      Mono || law.uniform_mass ? law.normal_force_with(range - d, vn, law.pair_damping)
                               : law.normal_force(range - d, vn, 1.0 / (a.inverse_mass + p.inverse_mass[j]));
  c[0] = magnitude * nx;
  c[1] = magnitude * ny;
  c[2] = magnitude * nz;
  overlap = max_of(overlap, Mono ? range - d : (range - d) / contact);
  return true;
}

// Adds the force of the walls (bottom and top of each walled direction) on a to f[3]; the
// overlap as in pair_force (a wall's contact diameter is 2 r_a).
template <bool Mono>
FLUIDBED_INLINE void add_wall_force(const ContactBody& a, const SpringDashpot& law, const BoxView& box, double f[3],
                                    double& overlap) {
  const double eta = Mono || law.uniform_mass ? law.wall_damping : law.damping_factor * std::sqrt(law.stiffness / a.inverse_mass);
  const double range = a.radius + law.force_range;
  for (int d = 0; d < 3; ++d) {
    if (!box.wall[d]) continue;
    const double gap_lo = a.x[d] - box.lo[d];
    if (gap_lo < range) {
      f[d] += law.normal_force_with(range - gap_lo, a.u[d], eta);
      overlap = max_of(overlap, Mono ? range - gap_lo : (range - gap_lo) / (2.0 * a.radius));
    }
    const double gap_hi = box.hi[d] - a.x[d];
    if (gap_hi < range) {
      f[d] -= law.normal_force_with(range - gap_hi, -a.u[d], eta);
      overlap = max_of(overlap, Mono ? range - gap_hi : (range - gap_hi) / (2.0 * a.radius));
    }
  }
}

}  // namespace fluidbed
