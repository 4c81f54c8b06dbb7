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

// F_t = -k_t xi - eta_t vt, limited to mu |F_n| (sliding): the spring is then set back to the
// stretch that the limited force implies, xi = -(F_t + eta_t vt) / k_t, so that it holds no
// more than friction allows when the slip stops. xi is in the tangent plane on entry.
FLUIDBED_INLINE void coulomb_force(double xi[3], const double vt[3], double normal_force, double mu, double k_t,
                                   double eta_t, double ft[3]) {
  for (int d = 0; d < 3; ++d) ft[d] = -k_t * xi[d] - eta_t * vt[d];
  const double f2 = ft[0] * ft[0] + ft[1] * ft[1] + ft[2] * ft[2];
  const double limit = mu * std::fabs(normal_force);
  if (f2 <= limit * limit) return;
  const double scale = limit / std::sqrt(f2);
  for (int d = 0; d < 3; ++d) {
    ft[d] *= scale;
    xi[d] = -(ft[d] + eta_t * vt[d]) / k_t;
  }
}

// How one evaluation uses and advances the springs (one pass of an integrator's stage):
//   the force comes from force_from (turned into the plane), advanced first by pre_dt vt;
//   the limited stretch is stored to limited_out when given;
//   advance_out = advance_from + advance_dt vt when given (advance_from: the limited stretch
//   itself when null).
// Verlet: force_from = the springs, pre_dt = dt, limited_out = the springs.
// Midpoint stage 1: force from the springs, limited_out = the springs, advance_out = the
// stage springs, advance_dt = dt/2; stage 2: force from the stage springs, advance_from =
// advance_out = the springs, advance_dt = dt.
struct ShearPass {
  double pre_dt = 0.0;
  double advance_dt = 0.0;
  bool store_limited = false;
  bool advance = false;
  bool advance_from_limited = false;
};

// One contact's tangential force (on a) for a pass, reading and writing its springs.
FLUIDBED_INLINE void tangential_contact(const ShearPass& pass, ShearSlot force_from, ShearSlot limited_out,
                                        ShearSlot advance_from, ShearSlot advance_out, const double n[3],
                                        const double vt[3], double normal_force, double mu, double k_t, double eta_t,
                                        double ft[3]) {
  double xi[3];
  force_from.load(xi);
  rotate_into_plane(xi, n);
  for (int d = 0; d < 3; ++d) xi[d] += pass.pre_dt * vt[d];
  coulomb_force(xi, vt, normal_force, mu, k_t, eta_t, ft);
  if (pass.store_limited) limited_out.store(xi);
  if (!pass.advance) return;
  double base[3];
  if (pass.advance_from_limited) {
    for (int d = 0; d < 3; ++d) base[d] = xi[d];
  } else {
    advance_from.load(base);
    rotate_into_plane(base, n);
  }
  for (int d = 0; d < 3; ++d) base[d] += pass.advance_dt * vt[d];
  advance_out.store(base);
}

// A contact that ended: both of its springs (the step's and the stage's) are released, so that
// a contact not touching holds none and a new one starts unstretched.
FLUIDBED_INLINE void release_contact(ShearSlot spring, ShearSlot stage_spring) {
  const double zero[3] = {0.0, 0.0, 0.0};
  spring.store(zero);
  stage_spring.store(zero);
}

}  // namespace fluidbed
