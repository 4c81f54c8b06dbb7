// Frictional contacts with rotation: the normal spring-dashpot (Eqs. 14-15) plus the
// Cundall-Strack tangential spring (tangential_law.hpp), for particle pairs and for the walls.
//
// Two passes over plain views, both gathers: every listed pair is evaluated once into its
// entry (force on the row's particle and n x F_t, its spring advanced), then every particle
// sums its entries, those naming it as partner first (ascending), then its own row (ascending),
// the order of the frictionless sweep, and adds its walls. Nothing is scattered, so the sums
// are the same for any thread count and a GPU build can take the bodies as they are.
#pragma once
#include <cmath>
#include <cstdint>

#include "core/reduce.hpp"
#include "particles/contact_force.hpp"
#include "particles/contact_history.hpp"
#include "particles/particle_store.hpp"
#include "particles/tangential_law.hpp"

namespace fluidbed {

// One state of the particles that contacts are evaluated at (the step's start or a stage).
struct RotatingView {
  std::uint8_t* wall_contacts;  // bit 2 d + side: the particle touched that wall at the last evaluation
  const double* position;
  const double* velocity;
  const double* angular_velocity;
  const double* radius;
  const double* inverse_mass;
  index_t stride;
};

// The springs a pass reads and writes: pairs per entry (3 m + d), walls per particle and side
// ((3 side + d) stride + i); pair_spring/pair_stage and wall_spring/wall_stage are the two
// arrays of each kind, which a contact that ends clears.
struct SpringArrays {
  double* pair_spring;
  double* pair_stage;
  double* wall_spring;
  double* wall_stage;
  double* pair_force_from;
  double* pair_limited_out;
  double* pair_advance_from;
  double* pair_advance_out;
  double* wall_force_from;
  double* wall_limited_out;
  double* wall_advance_from;
  double* wall_advance_out;
};

struct ContactReduction {
  double overlap = 0.0;
  void merge(const ContactReduction& o) { overlap = max_of(overlap, o.overlap); }
};

namespace frictional_detail {

FLUIDBED_INLINE void cross(const double a[3], const double b[3], double c[3]) {
  c[0] = a[1] * b[2] - a[2] * b[1];
  c[1] = a[2] * b[0] - a[0] * b[2];
  c[2] = a[0] * b[1] - a[1] * b[0];
}

FLUIDBED_INLINE ShearSlot pair_slot(double* springs, std::int32_t m) { return {springs + 3 * static_cast<index_t>(m), 1}; }
FLUIDBED_INLINE ShearSlot wall_slot(double* springs, int side, index_t i, index_t s) {
  return {springs + 3 * side * s + i, s};
}

// Normal and tangential force on a at a contact of unit normal n (from the partner to a),
// normal force magnitude fn, and contact-point relative velocity v; c = F_n n + F_t, w = n x F_t
// (a pair's entry then keeps w l_a / r_a, the same for both partners: torque = -r w on each).
FLUIDBED_INLINE void contact_forces(const ShearPass& pass, ShearSlot from, ShearSlot limited, ShearSlot advance_from,
                                    ShearSlot advance_out, const double n[3], const double v[3], double fn, double mu,
                                    double k_t, double eta_t, double c[3], double w[3]) {
  double vt[3], ft[3];
  tangential_part(v, n, vt);
  tangential_contact(pass, from, limited, advance_from, advance_out, n, vt, fn, mu, k_t, eta_t, ft);
  for (int d = 0; d < 3; ++d) c[d] = fn * n[d] + ft[d];
  cross(n, ft, w);
}

}  // namespace frictional_detail

// Pass 1: every listed pair into its entry of `history` (contribution, touching, springs).
inline ContactReduction evaluate_pairs(const RotatingView& p, ContactHistory& history, const SpringDashpot& law,
                                       const TangentialSpring& tangential, const BoxView& box, const ShearPass& pass,
                                       const SpringArrays& springs, index_t count) {
  const std::int32_t* rows = history.row_start.data();
  const std::int32_t* partner = history.partner.data();
  const std::uint8_t* image = history.image.data();
  double* contribution = history.contribution.data();
  std::uint8_t* touching = history.touching.data();
  const index_t s = p.stride;
  return for_each_reduce<ContactReduction>(count, [=, &box](index_t i, ContactReduction& acc) {
    using namespace frictional_detail;
    for (std::int32_t m = rows[i]; m < rows[i + 1]; ++m) {
      const std::int32_t j = partner[m];
      double dx[3];
      for (int d = 0; d < 3; ++d) dx[d] = p.position[d * s + i] - p.position[d * s + j] - box.image_shift[image[m]][d];
      const double range = p.radius[i] + p.radius[j] + law.force_range;
      const double d2 = dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2];
      if (!(d2 < range * range && d2 > 0.0)) {  // apart: a contact that just ended lets its springs go
        if (touching[m]) release_contact(pair_slot(springs.pair_spring, m), pair_slot(springs.pair_stage, m));
        touching[m] = 0;
        continue;
      }
      touching[m] = 1;
      const double dist = std::sqrt(d2);
      const double n[3] = {dx[0] / dist, dx[1] / dist, dx[2] / dist};
      // The contact point divides the centre line in the ratio of the radii: lever arms
      // l_a = r_a dist / (r_a + r_b) and l_b sum to dist, which conserves angular momentum
      // (orbital plus spin) exactly. Its velocity relative to b: u_a - u_b - (l_a w_a + l_b w_b) x n.
      const double arm_per_radius = dist / (p.radius[i] + p.radius[j]);
      double v[3], spin[3], spin_x_n[3];
      for (int d = 0; d < 3; ++d) {
        v[d] = p.velocity[d * s + i] - p.velocity[d * s + j];
        spin[d] = arm_per_radius * (p.radius[i] * p.angular_velocity[d * s + i] + p.radius[j] * p.angular_velocity[d * s + j]);
      }
      cross(spin, n, spin_x_n);
      for (int d = 0; d < 3; ++d) v[d] -= spin_x_n[d];
      const double vn = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
      const double reduced_mass = 1.0 / (p.inverse_mass[i] + p.inverse_mass[j]);
      const double fn = law.normal_force(range - dist, vn, reduced_mass);
      contact_forces(pass, pair_slot(springs.pair_force_from, m), pair_slot(springs.pair_limited_out, m),
                     pair_slot(springs.pair_advance_from, m), pair_slot(springs.pair_advance_out, m), n, v, fn,
                     tangential.friction, tangential.stiffness, tangential.damping(reduced_mass),
                     contribution + 6 * static_cast<index_t>(m), contribution + 6 * static_cast<index_t>(m) + 3);
      for (int d = 3; d < 6; ++d) contribution[6 * static_cast<index_t>(m) + d] *= arm_per_radius;
      acc.overlap = max_of(acc.overlap, (range - dist) / (p.radius[i] + p.radius[j]));
    }
  });
}

// The walls' normal and tangential forces on particle i, added to f and torque.
FLUIDBED_INLINE void add_frictional_walls(const RotatingView& p, index_t i, const SpringDashpot& law,
                                          const TangentialSpring& tangential, const BoxView& box,
                                          const ShearPass& pass, const SpringArrays& springs, double f[3],
                                          double torque[3], double& overlap) {
  using namespace frictional_detail;
  const index_t s = p.stride;
  const double r = p.radius[i];
  const double mass = 1.0 / p.inverse_mass[i];
  const double range = r + law.force_range;
  for (int side = 0; side < wall_sides; ++side) {
    const int d = side / 2;
    if (!box.wall[d]) continue;  // periodic: no wall, its springs stay zero
    const double outward = side % 2 == 0 ? 1.0 : -1.0;  // the wall's normal, towards the particle
    const double gap = side % 2 == 0 ? p.position[d * s + i] - box.lo[d] : box.hi[d] - p.position[d * s + i];
    const std::uint8_t bit = static_cast<std::uint8_t>(1u << side);
    if (gap >= range) {
      if (p.wall_contacts[i] & bit)
        release_contact(wall_slot(springs.wall_spring, side, i, s), wall_slot(springs.wall_stage, side, i, s));
      p.wall_contacts[i] &= static_cast<std::uint8_t>(~bit);
      continue;
    }
    p.wall_contacts[i] |= bit;
    const ShearSlot limited = wall_slot(springs.wall_limited_out, side, i, s);
    const ShearSlot advance_out = wall_slot(springs.wall_advance_out, side, i, s);
    double n[3] = {0.0, 0.0, 0.0};
    n[d] = outward;
    // the contact point lies on the wall: lever arm = the gap
    double v[3], spin[3], spin_x_n[3];
    for (int c = 0; c < 3; ++c) {
      v[c] = p.velocity[c * s + i];
      spin[c] = gap * p.angular_velocity[c * s + i];
    }
    cross(spin, n, spin_x_n);
    for (int c = 0; c < 3; ++c) v[c] -= spin_x_n[c];
    const double fn = law.normal_force(range - gap, v[d] * outward, mass);
    double c[3], w[3];
    contact_forces(pass, wall_slot(springs.wall_force_from, side, i, s), limited,
                   wall_slot(springs.wall_advance_from, side, i, s), advance_out, n, v, fn, tangential.wall_friction,
                   tangential.stiffness, tangential.damping(mass), c, w);
    for (int k = 0; k < 3; ++k) {
      f[k] += c[k];
      torque[k] -= gap * w[k];  // (-gap n) x F_t
    }
    overlap = max_of(overlap, (range - gap) / (2.0 * r));
  }
}

// Pass 2 for particle i: the sum of its entries and its walls, into f and torque.
FLUIDBED_INLINE void gather_contacts(const RotatingView& p, index_t i, const ContactHistory& history,
                                     const SpringDashpot& law, const TangentialSpring& tangential,
                                     const BoxView& box, const ShearPass& pass, const SpringArrays& springs,
                                     double f[3], double torque[3], double& overlap) {
  const std::int32_t* incoming = history.incoming_entry.data();
  const double* contribution = history.contribution.data();
  const std::uint8_t* touching = history.touching.data();
  double w[3] = {0.0, 0.0, 0.0};
  for (int d = 0; d < 3; ++d) f[d] = 0.0;
  for (std::int32_t q = history.incoming_start[i]; q < history.incoming_start[i + 1]; ++q) {
    const std::int32_t m = incoming[q];
    if (!touching[m]) continue;
    for (int d = 0; d < 3; ++d) {
      f[d] -= contribution[6 * m + d];
      w[d] += contribution[6 * m + 3 + d];
    }
  }
  for (std::int32_t m = history.row_start[i]; m < history.row_start[i + 1]; ++m) {
    if (!touching[m]) continue;
    for (int d = 0; d < 3; ++d) {
      f[d] += contribution[6 * m + d];
      w[d] += contribution[6 * m + 3 + d];
    }
  }
  for (int d = 0; d < 3; ++d) torque[d] = -p.radius[i] * w[d];  // both partners: -r (n x F_t)
  add_frictional_walls(p, i, law, tangential, box, pass, springs, f, torque, overlap);
}

// The moment of inertia's inverse of a solid sphere, 1 / (2/5 m r^2).
FLUIDBED_INLINE double inverse_inertia(double inverse_mass, double radius) {
  return 2.5 * inverse_mass / (radius * radius);
}

}  // namespace fluidbed
