// Tangential contact of Cundall & Strack (1979): a linear spring on the tangential
// displacement xi accumulated while two surfaces touch, a dashpot on the tangential slip
// velocity, and the Coulomb limit |F_t| <= mu |F_n|. Beside the normal SpringDashpot, one small
// evaluator that the frictional kernels call per contact (particle pair or wall).
#pragma once
#include <cmath>

#include "core/parallel.hpp"

namespace fluidbed {

struct TangentialSpring {
  double stiffness = 0.0;       // k_t [N/m]; 2/7 k makes the tangential and normal periods agree
  double damping_factor = 0.0;  // eta_t = damping_factor sqrt(m_t k_t), as Eq. 15 with e_t
  double friction = 0.0;        // mu of particle-particle contacts
  double wall_friction = 0.0;   // mu of particle-wall contacts

  bool active() const { return friction > 0.0 || wall_friction > 0.0; }

  // The contact point of two spheres moves tangentially as a body of mass m_t = 2/7 m_ab
  // (1/m_t = sum over both of 1/m + r^2/I, with I = 2/5 m r^2); for a wall m_ab = m_a.
  double damping(double reduced_mass) const {
    return damping_factor * std::sqrt(2.0 / 7.0 * reduced_mass * stiffness);
  }
};

// A tangential spring's displacement, read from and written to strided storage (pairs keep
// theirs per list entry, walls per particle and side).
struct ShearSlot {
  double* base;
  index_t step;
  FLUIDBED_INLINE void load(double xi[3]) const {
    for (int d = 0; d < 3; ++d) xi[d] = base[d * step];
  }
  FLUIDBED_INLINE void store(const double xi[3]) const {
    for (int d = 0; d < 3; ++d) base[d * step] = xi[d];
  }
};

// The spring's displacement turned into the current tangent plane (normal n, unit) with its
// length kept: the contact plane rotates with the pair, the stored stretch must follow it.
FLUIDBED_INLINE void rotate_into_plane(double xi[3], const double n[3]) {
  const double before2 = xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2];
  if (before2 == 0.0) return;
  const double along = xi[0] * n[0] + xi[1] * n[1] + xi[2] * n[2];
  for (int d = 0; d < 3; ++d) xi[d] -= along * n[d];
  const double after2 = xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2];
  if (after2 == 0.0) return;
  const double scale = std::sqrt(before2 / after2);
  for (int d = 0; d < 3; ++d) xi[d] *= scale;
}

// The tangential component vt of the contact point's relative velocity.
FLUIDBED_INLINE void tangential_part(const double v[3], const double n[3], double vt[3]) {
  const double vn = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
  for (int d = 0; d < 3; ++d) vt[d] = v[d] - vn * n[d];
}

// F_t = -k_t xi - eta_t vt, limited to `limit` = mu |F_n| (sliding): the spring is then set back to the
// stretch that the limited force implies, xi = -(F_t + eta_t vt) / k_t, so that it holds no
// more than friction allows when the slip stops. xi is in the tangent plane on entry.
FLUIDBED_INLINE void coulomb_force(double xi[3], const double vt[3], double limit, double k_t, double eta_t,
                                   double ft[3]) {
  for (int d = 0; d < 3; ++d) ft[d] = -k_t * xi[d] - eta_t * vt[d];
  const double f2 = ft[0] * ft[0] + ft[1] * ft[1] + ft[2] * ft[2];
  if (f2 <= limit * limit) return;
  const double scale = limit / std::sqrt(f2);
  for (int d = 0; d < 3; ++d) {
    ft[d] *= scale;
    xi[d] = -(ft[d] + eta_t * vt[d]) / k_t;
  }
}

// Rolling resistance: the elastic-plastic spring-dashpot of Ai, Chen, Rotter & Ooi (2011, their
// model C), on the relative rolling rotation theta (d theta / dt = the part of w_a - w_b in the
// tangent plane): M_r = -k_r theta - C_r w_r, the spring's part limited to mu_r R* |F_n| (and the
// dashpot off at the limit), with k_r = 2.25 mu_r^2 R*^2 k and C_r = damping_ratio 2 sqrt(I_r k_r).
// Chosen over a constant directional torque because its spring holds a resting contact still
// (a constant torque flips sign with every small rotation, and chatters in a bed at rest).
struct RollingSpring {
  double friction = 0.0;       // mu_r of particle-particle contacts (R* = r_a r_b / (r_a + r_b))
  double wall_friction = 0.0;  // mu_r of particle-wall contacts (R* = r)
  double damping_ratio = 0.3;  // Ai et al.'s eta_r
  static constexpr double stiffness_factor = 2.25;

  bool active() const { return friction > 0.0 || wall_friction > 0.0; }
  double stiffness(double mu_r, double effective_radius, double normal_stiffness) const {
    return stiffness_factor * mu_r * mu_r * effective_radius * effective_radius * normal_stiffness;
  }
  // I_r = (1 / (I_a + m_a r_a^2) + 1 / (I_b + m_b r_b^2))^-1, with I + m r^2 = 7/5 m r^2 for a solid sphere.
  double damping(double rolling_inertia, double k_r) const { return damping_ratio * 2.0 * std::sqrt(rolling_inertia * k_r); }
};

// How one evaluation uses and advances the springs (one pass of an integrator's stage). Each
// kind of spring has two arrays: the step's springs and the midpoint stage's.
//   the force comes from the springs (the stage's with force_from_stage), turned into the plane
//   and advanced first by pre_dt v_t;
//   the limited stretch is stored back into the springs when store_limited;
//   with advance, the springs (or the limited stretch itself) plus advance_dt v_t go into the
//   springs, or the stage's with advance_into_stage.
struct ShearPass {
  double pre_dt = 0.0;
  double advance_dt = 0.0;
  bool store_limited = false;
  bool advance = false;
  bool advance_from_limited = false;
  bool force_from_stage = false;
  bool advance_into_stage = false;

  static ShearPass read_only() { return {}; }
  // xi_{n+1} = xi_n + dt v_t(x_{n+1}, u_{n+1/2}); the force from it
  static ShearPass verlet(double dt) {
    ShearPass p;
    p.pre_dt = dt;
    p.store_limited = true;
    return p;
  }
  // force from xi_n (limited in place); xi_{1/2} = xi_n + dt/2 v_t(n) into the stage's
  static ShearPass midpoint_first(double dt) {
    ShearPass p;
    p.store_limited = p.advance = p.advance_from_limited = p.advance_into_stage = true;
    p.advance_dt = 0.5 * dt;
    return p;
  }
  // force from xi_{1/2}; xi_{n+1} = xi_n + dt v_t(1/2)
  static ShearPass midpoint_second(double dt) {
    ShearPass p;
    p.advance = p.force_from_stage = true;
    p.advance_dt = dt;
    return p;
  }
};

// The rolling law of Ai et al. (model C): the spring's torque alone is limited to `limit`; at
// the limit (full mobilisation) the spring holds just that and the dashpot is off, below it the
// dashpot adds -C_r w. (Limiting the sum, as Coulomb's law does, would let a strongly damped
// spring store more than the limit and give it back when the motion stops.)
FLUIDBED_INLINE void plastic_spring_torque(double theta[3], const double w[3], double limit, double k_r, double c_r,
                                           double torque[3]) {
  for (int d = 0; d < 3; ++d) torque[d] = -k_r * theta[d];
  const double t2 = torque[0] * torque[0] + torque[1] * torque[1] + torque[2] * torque[2];
  if (t2 > limit * limit) {
    const double scale = limit / std::sqrt(t2);
    for (int d = 0; d < 3; ++d) {
      torque[d] *= scale;
      theta[d] = -torque[d] / k_r;
    }
    return;
  }
  for (int d = 0; d < 3; ++d) torque[d] -= c_r * w[d];
}

// One contact's springs: the step's and the stage's slots.
struct SpringSlots {
  ShearSlot spring, stage;
};

// One contact's tangential force (on a) for a pass, reading and writing its springs;
// `limit` = mu |F_n|. Plastic: the rolling law instead (plastic_spring_torque).
template <bool Plastic = false>
FLUIDBED_INLINE void tangential_contact(const ShearPass& pass, const SpringSlots& slots, const double n[3],
                                        const double vt[3], double limit, double k_t, double eta_t, double ft[3]) {
  double xi[3];
  (pass.force_from_stage ? slots.stage : slots.spring).load(xi);
  rotate_into_plane(xi, n);
  for (int d = 0; d < 3; ++d) xi[d] += pass.pre_dt * vt[d];
  if constexpr (Plastic)
    plastic_spring_torque(xi, vt, limit, k_t, eta_t, ft);
  else
    coulomb_force(xi, vt, limit, k_t, eta_t, ft);
  if (pass.store_limited) slots.spring.store(xi);
  if (!pass.advance) return;
  double base[3];
  if (pass.advance_from_limited) {
    for (int d = 0; d < 3; ++d) base[d] = xi[d];
  } else {
    slots.spring.load(base);
    rotate_into_plane(base, n);
  }
  for (int d = 0; d < 3; ++d) base[d] += pass.advance_dt * vt[d];
  (pass.advance_into_stage ? slots.stage : slots.spring).store(base);
}

// A contact that ended: both of its springs (the step's and the stage's) are released, so that
// a contact not touching holds none and a new one starts unstretched.
FLUIDBED_INLINE void release_contact(const SpringSlots& slots) {
  const double zero[3] = {0.0, 0.0, 0.0};
  slots.spring.store(zero);
  slots.stage.store(zero);
}

}  // namespace fluidbed
