// Frictional contacts with rotation: the normal spring-dashpot (Eqs. 14-15) plus the
// Cundall-Strack tangential spring and, when asked for, the rolling spring (tangential_law.hpp),
// for particle pairs and for the walls.
//
// The per-contact bodies: a listed pair (evaluate_entry) and the walls of one particle; the
// sweep that sums them in a fixed order is frictional_sweep.hpp.
#pragma once
#include <cmath>
#include <cstdint>

#include "core/reduce.hpp"
#include "particles/contact_force.hpp"
#include "particles/contact_history.hpp"
#include "particles/hertz_mindlin.hpp"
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
  // > 0: every particle has this radius and one mass (the kernels built for it, Mono, then read
  // neither array for a partner)
  double common_radius = 0.0;
};

// One particle's state at the evaluation, read once: a row's particle (with its position) or a
// touching partner (its motion alone; the separation test read its position).
struct RotatingBody {
  double x[3], u[3], w[3], radius, inverse_mass;
  template <bool Mono>
  FLUIDBED_INLINE static RotatingBody load(const RotatingView& p, index_t i) {
    RotatingBody b = motion_of<Mono>(p, i, 0.0);
    for (int d = 0; d < 3; ++d) b.x[d] = p.position[d * p.stride + i];
    b.inverse_mass = p.inverse_mass[i];
    return b;
  }
  // With one mass and radius (Mono) the partner's are those of the row's particle, `common_inverse_mass`.
  template <bool Mono>
  FLUIDBED_INLINE static RotatingBody motion_of(const RotatingView& p, index_t j, double common_inverse_mass) {
    RotatingBody b;
    for (int d = 0; d < 3; ++d) {
      b.u[d] = p.velocity[d * p.stride + j];
      b.w[d] = p.angular_velocity[d * p.stride + j];
    }
    b.radius = Mono ? p.common_radius : p.radius[j];
    b.inverse_mass = Mono ? common_inverse_mass : p.inverse_mass[j];
    return b;
  }
};

// One kind of spring (tangential or rolling): the step's and the stage's, of the pairs (per
// entry, x y z of entry m at 3 m) and of the walls (per particle and side, (3 side + d) stride + i).
struct SpringSet {
  double* pair = nullptr;
  double* pair_stage = nullptr;
  double* wall = nullptr;
  double* wall_stage = nullptr;
  FLUIDBED_INLINE SpringSlots of_pair(std::int32_t m) const {
    return {{pair + 3 * static_cast<index_t>(m), 1}, {pair_stage + 3 * static_cast<index_t>(m), 1}};
  }
  FLUIDBED_INLINE SpringSlots of_wall(int side, index_t i, index_t s) const {
    return {{wall + 3 * side * s + i, s}, {wall_stage + 3 * side * s + i, s}};
  }
};

// The contact laws as the kernels take them.
struct FrictionalLaws {
  SpringDashpot normal;
  TangentialSpring tangential;
  RollingSpring rolling;
  bool rolls = false;  // rolling.active(): the rolling springs exist
  // One mass for every particle: the dashpots' constants, computed once (normal: in `normal`).
  bool uniform_mass = false;
  double pair_tangential_damping = 0.0, wall_tangential_damping = 0.0;
  double pair_reduced_mass = 0.0;  // m / 2, with one mass
  // Hertz-Mindlin instead of the linear spring-dashpot (`normal` then gives only the force range)
  bool hertz = false;
  HertzMindlin hertz_law;

  // The response of one contact at compression delta: Hertz-Mindlin, or the linear springs with
  // the dashpots of Eq. 15 (from the one-mass constants where they exist).
  FLUIDBED_INLINE ContactResponse respond(double delta, double vn, double effective_radius, double reduced_mass,
                                          bool wall) const {
    if (hertz) return hertz_mindlin_response(hertz_law, delta, vn, effective_radius, reduced_mass);
    const double eta_n = uniform_mass ? (wall ? normal.wall_damping : normal.pair_damping)
                                      : normal.damping_factor * std::sqrt(reduced_mass * normal.stiffness);
    const double eta_t = uniform_mass ? (wall ? wall_tangential_damping : pair_tangential_damping)
                                      : tangential.damping(reduced_mass);
    return {normal.normal_force_with(delta, vn, eta_n), tangential.stiffness, eta_t, normal.stiffness};
  }
};

struct ContactReduction {
  double overlap = 0.0;
  void merge(const ContactReduction& o) { overlap = max_of(overlap, o.overlap); }
};

namespace frictional_detail {

// A solid sphere's moment of inertia about a point of its surface, I + m r^2 = 7/5 m r^2 (the
// rolling law's I_r, RollingSpring::damping).
FLUIDBED_INLINE double inertia_about_contact(double inverse_mass, double radius) {
  return 1.4 * radius * radius / inverse_mass;
}

FLUIDBED_INLINE void cross(const double a[3], const double b[3], double c[3]) {
  c[0] = a[1] * b[2] - a[2] * b[1];
  c[1] = a[2] * b[0] - a[0] * b[2];
  c[2] = a[0] * b[1] - a[1] * b[0];
}

// The rolling torque on a: the spring on the part of w_rel in the tangent plane.
FLUIDBED_INLINE void rolling_torque(const ShearPass& pass, const SpringSlots& slots, const double n[3],
                                    const double relative_spin[3], double fn, double normal_stiffness, double mu_r,
                                    double effective_radius, double rolling_inertia, const FrictionalLaws& laws,
                                    double torque[3]) {
  double w[3];
  tangential_part(relative_spin, n, w);
  const double k_r = laws.rolling.stiffness(mu_r, effective_radius, normal_stiffness);
  tangential_contact<true>(pass, slots, n, w, mu_r * effective_radius * std::fabs(fn), k_r,
                           laws.rolling.damping(rolling_inertia, k_r), torque);
}

}  // namespace frictional_detail

// The separation of a listed pair and its square, rounded the same wherever it is inlined (the
// fused multiply-adds are spelled out, so no copy contracts its own way).
FLUIDBED_INLINE double pair_separation(const RotatingBody& a, const RotatingView& p, std::int32_t j, std::uint8_t code,
                                       const BoxView& box, double dx[3]) {
  const index_t s = p.stride;
  for (int d = 0; d < 3; ++d) dx[d] = a.x[d] - p.position[d * s + j] - box.image_shift[code][d];
#ifdef __FMA__
  return std::fma(dx[0], dx[0], std::fma(dx[1], dx[1], dx[2] * dx[2]));
#else
  return dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2];
#endif
}

// The centre distance within which row particle a and partner j touch: their radii and the
// force range.
template <bool Mono>
FLUIDBED_INLINE double contact_range(const RotatingBody& a, const RotatingView& p, std::int32_t j,
                                     const FrictionalLaws& laws) {
  return a.radius + (Mono ? a.radius : p.radius[j]) + laws.normal.force_range;
}

// One listed pair's separation test (row particle a, partner j through image `code`, entry m):
// false when apart (a contact that just ended releases its springs); else true, with the
// separation dx and its square d2. touching[m] says which; it is written only when it changes: a
// byte store may alias anything, and would make the compiler reload every pointer.
template <bool Mono>
FLUIDBED_INLINE bool entry_touches(const RotatingBody& a, const RotatingView& p, std::int32_t j, std::uint8_t code,
                                   std::int32_t m, std::uint8_t* touching, const FrictionalLaws& laws,
                                   const BoxView& box, const SpringSet& shear, const SpringSet& roll, double dx[3],
                                   double& d2) {
  d2 = pair_separation(a, p, j, code, box, dx);
  const double range = contact_range<Mono>(a, p, j, laws);
  if (!(d2 < range * range && d2 > 0.0)) {
    if (touching[m]) {
      release_contact(shear.of_pair(m));
      if (laws.rolls) release_contact(roll.of_pair(m));
      touching[m] = 0;
    }
    return false;
  }
  if (!touching[m]) touching[m] = 1;
  return true;
}

// The touching partners of one row (or one cross entry), found by the separation test and
// evaluated together afterwards: one call per row rather than one per contact, so that the test
// loop keeps the row's values in registers (a call may clobber every vector register).
struct FoundContacts {
  static constexpr int capacity = 16;
  int count = 0;
  std::int32_t partner[capacity], entry[capacity];
  double dx[capacity][3], d2[capacity];
  FLUIDBED_INLINE void add(std::int32_t j, std::int32_t m, const double separation[3], double square) {
    partner[count] = j;
    entry[count] = m;
    for (int d = 0; d < 3; ++d) dx[count][d] = separation[d];
    d2[count] = square;
    ++count;
  }
};

// The contact of a pair found touching (a the row's particle, b its partner, separation dx, d2
// from pair_separation, range the sum of the radii and the force range): its contribution c,
// the force on a (3), n x F_t times l_a / r_a (3: torque -r w on each partner) and, with rolling
// resistance, the rolling torque on a (3).
template <bool Mono>
FLUIDBED_INLINE void evaluate_contact(const RotatingBody& a, const RotatingBody& b, std::int32_t m, const double dx[3],
                                      double d2, double range, const FrictionalLaws& laws, const ShearPass& pass,
                                      const SpringSet& shear, const SpringSet& roll, double c[9], double& overlap) {
  using namespace frictional_detail;
  const double dist = std::sqrt(d2);
  const double n[3] = {dx[0] / dist, dx[1] / dist, dx[2] / dist};
  // The contact point divides the centre line in the ratio of the radii: lever arms
  // l_a = r_a dist / (r_a + r_b) and l_b sum to dist, which conserves angular momentum
  // (orbital plus spin) exactly. Its velocity relative to b: u_a - u_b - (l_a w_a + l_b w_b) x n.
  const double arm_per_radius = dist / (a.radius + b.radius);
  double v[3], spin[3], spin_x_n[3];
  for (int d = 0; d < 3; ++d) {
    v[d] = a.u[d] - b.u[d];
    spin[d] = arm_per_radius * (a.radius * a.w[d] + b.radius * b.w[d]);
  }
  cross(spin, n, spin_x_n);
  for (int d = 0; d < 3; ++d) v[d] -= spin_x_n[d];
  const double vn = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
  const double reduced_mass = laws.uniform_mass ? laws.pair_reduced_mass : 1.0 / (a.inverse_mass + b.inverse_mass);
  const double effective_radius = a.radius * b.radius / (a.radius + b.radius);
  const ContactResponse response = laws.respond(range - dist, vn, effective_radius, reduced_mass, false);
  const double fn = response.normal_force;
  double vt[3], ft[3];
  tangential_part(v, n, vt);
  tangential_contact(pass, shear.of_pair(m), n, vt, laws.tangential.friction * std::fabs(fn),
                     response.tangential_stiffness, response.tangential_damping, ft);
  for (int d = 0; d < 3; ++d) c[d] = fn * n[d] + ft[d];
  cross(n, ft, c + 3);
  for (int d = 3; d < 6; ++d) c[d] *= arm_per_radius;
  if (laws.rolls) {
    double relative_spin[3];
    for (int d = 0; d < 3; ++d) relative_spin[d] = a.w[d] - b.w[d];
    const double inertia_a = inertia_about_contact(a.inverse_mass, a.radius);
    const double inertia_b = inertia_about_contact(b.inverse_mass, b.radius);
    rolling_torque(pass, roll.of_pair(m), n, relative_spin, fn, response.normal_stiffness, laws.rolling.friction,
                   effective_radius, inertia_a * inertia_b / (inertia_a + inertia_b), laws, c + 6);
  }
  overlap = max_of(overlap, (range - dist) / (a.radius + b.radius));
}

// The contributions c[k] of the found contacts of row particle a (evaluate_contact's). Not
// inlined: the sweep calls it from two places (cross entries and rows), and each inlined copy
// could contract its multiply-adds its own way; which entries are cross entries depends on the
// thread count, so the results would too.
template <bool Mono>
__attribute__((noinline)) void evaluate_contacts(const RotatingBody& a, const RotatingView& p,
                                                 const FoundContacts& found, const FrictionalLaws& laws,
                                                 const ShearPass& pass, const SpringSet& shear, const SpringSet& roll,
                                                 double (*c)[9], double& overlap) {
  for (int k = 0; k < found.count; ++k) {
    const std::int32_t j = found.partner[k];
    const double range = contact_range<Mono>(a, p, j, laws);
    const RotatingBody b = RotatingBody::motion_of<Mono>(p, j, a.inverse_mass);
    evaluate_contact<Mono>(a, b, found.entry[k], found.dx[k], found.d2[k], range, laws, pass, shear, roll, c[k], overlap);
  }
}

// Whether a particle (state a) lies within the force range of a wall: when it does not, and
// touched none at the last evaluation, add_frictional_walls would change nothing.
FLUIDBED_INLINE bool near_a_wall(const RotatingBody& a, const FrictionalLaws& laws, const BoxView& box) {
  const double range = a.radius + laws.normal.force_range;
  bool near = false;
  for (int d = 0; d < 3; ++d) near |= box.wall[d] && (a.x[d] - box.lo[d] < range || box.hi[d] - a.x[d] < range);
  return near;
}

// The walls' normal, tangential and rolling forces on particle i (state a), added to f and
// torque; `touched` (bit 2 d + side) is updated to the walls it touches now.
FLUIDBED_INLINE void add_frictional_walls(const RotatingBody& a, index_t i, index_t s, std::uint8_t& touched,
                                          const FrictionalLaws& laws, const BoxView& box, const ShearPass& pass,
                                          const SpringSet& shear, const SpringSet& roll, double f[3],
                                          double torque[3], double& overlap) {
  using namespace frictional_detail;
  const double r = a.radius;
  const double mass = 1.0 / a.inverse_mass;
  const double range = r + laws.normal.force_range;
  for (int side = 0; side < wall_sides; ++side) {
    const int d = side / 2;
    if (!box.wall[d]) continue;  // periodic: no wall, its springs stay zero
    const double outward = side % 2 == 0 ? 1.0 : -1.0;  // the wall's normal, towards the particle
    const double gap = side % 2 == 0 ? a.x[d] - box.lo[d] : box.hi[d] - a.x[d];
    const std::uint8_t bit = static_cast<std::uint8_t>(1u << side);
    if (gap >= range) {
      if (touched & bit) {
        release_contact(shear.of_wall(side, i, s));
        if (laws.rolls) release_contact(roll.of_wall(side, i, s));
      }
      if (pass.advance_into_stage) {  // apart at x_n: a contact that begins at the midpoint starts unstretched
        const double zero[3] = {0.0, 0.0, 0.0};
        shear.of_wall(side, i, s).stage.store(zero);  // (a re-sort leaves another particle's there)
        if (laws.rolls) roll.of_wall(side, i, s).stage.store(zero);
      }
      touched &= static_cast<std::uint8_t>(~bit);
      continue;
    }
    touched |= bit;
    double n[3] = {0.0, 0.0, 0.0};
    n[d] = outward;
    // the contact point lies on the wall: lever arm = the gap
    double v[3], spin[3], spin_x_n[3];
    for (int c = 0; c < 3; ++c) {
      v[c] = a.u[c];
      spin[c] = gap * a.w[c];
    }
    cross(spin, n, spin_x_n);
    for (int c = 0; c < 3; ++c) v[c] -= spin_x_n[c];
    const ContactResponse response = laws.respond(range - gap, v[d] * outward, r, mass, true);
    const double fn = response.normal_force;
    double vt[3], ft[3], n_x_ft[3];
    tangential_part(v, n, vt);
    tangential_contact(pass, shear.of_wall(side, i, s), n, vt, laws.tangential.wall_friction * std::fabs(fn),
                       response.tangential_stiffness, response.tangential_damping, ft);
    cross(n, ft, n_x_ft);
    for (int k = 0; k < 3; ++k) {
      f[k] += fn * n[k] + ft[k];
      torque[k] -= gap * n_x_ft[k];  // (-gap n) x F_t
    }
    if (laws.rolls) {
      double rolling[3];
      rolling_torque(pass, roll.of_wall(side, i, s), n, a.w, fn, response.normal_stiffness, laws.rolling.wall_friction,
                     r, inertia_about_contact(a.inverse_mass, r), laws, rolling);
      for (int k = 0; k < 3; ++k) torque[k] += rolling[k];
    }
    overlap = max_of(overlap, (range - gap) / (2.0 * r));
  }
}

// The moment of inertia's inverse of a solid sphere, 1 / (2/5 m r^2).
FLUIDBED_INLINE double inverse_inertia(double inverse_mass, double radius) {
  return 2.5 * inverse_mass / (radius * radius);
}

}  // namespace fluidbed
