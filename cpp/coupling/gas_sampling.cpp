#include "coupling/gas_sampling.hpp"

#include <cmath>

namespace fluidbed {

namespace {

// The two grid nodes bracketing coordinate x along one direction and the weight of the upper.
// Nodes sit at lo + (i + offset) h, i in [0, n) (n + 1 nodes for faces along a bounded
// direction: `nodes`). Periodic directions wrap; bounded ones clamp (constant extrapolation in
// the half cell next to a wall).
struct Bracket {
  index_t lo, hi;
  double upper;
};

FLUIDBED_INLINE Bracket bracket(double x, double origin, double h, double offset, index_t nodes,
                                bool periodic) {
  if (nodes == 1) return {0, 0, 0.0};
  const double s = (x - origin) / h - offset;
  index_t i = static_cast<index_t>(std::floor(s));
  double t = s - static_cast<double>(i);
  if (periodic) {
    i = ((i % nodes) + nodes) % nodes;
    return {i, (i + 1) % nodes, t};
  }
  if (i < 0) return {0, 0, 0.0};
  if (i >= nodes - 1) return {nodes - 1, nodes - 1, 0.0};
  return {i, i + 1, t};
}

// Trilinear interpolation of a field stored with Layout L (interior index (i, j, k) at
// L.at(i, j, k)); `face` is the direction of the face component, or -1 for cell centres. With
// interior_only, the boundary faces of a bounded direction are skipped (their values are set by
// boundary conditions, e.g. div(tau) is zero there) and the nearest interior face is used.
FLUIDBED_INLINE double interpolate(const double* field, const Layout& L, const Grid& g, int face,
                                   double x, double y, double z, bool interior_only = false) {
  const double coord[3] = {x, y, z};
  Bracket b[3];
  for (int d = 0; d < 3; ++d) {
    const bool on_face = d == face;
    const bool periodic = g.box.periodic[d];
    const double h = g.spacing(d);
    if (on_face && !periodic && interior_only) {
      b[d] = bracket(coord[d], g.box.lo[d] + h, h, 0.0, g.cells[d] - 1, false);
      b[d].lo += 1;
      b[d].hi += 1;
      continue;
    }
    const index_t nodes = g.cells[d] + (on_face && !periodic ? 1 : 0);
    b[d] = bracket(coord[d], g.box.lo[d], h, on_face ? 0.0 : 0.5, nodes, periodic);
  }
  double value = 0.0;
  for (int a = 0; a < 2; ++a)
    for (int c = 0; c < 2; ++c)
      for (int e = 0; e < 2; ++e) {
        const double w = (a ? b[0].upper : 1.0 - b[0].upper) * (c ? b[1].upper : 1.0 - b[1].upper) *
                         (e ? b[2].upper : 1.0 - b[2].upper);
        if (w == 0.0) continue;
        value += w * field[L.at(a ? b[0].hi : b[0].lo, c ? b[1].hi : b[1].lo, e ? b[2].hi : b[2].lo)];
      }
  return value;
}

}  // namespace

void sample_gas(const GasSolver& gas, ParticleStore& particles) {
  if (!particles.has_fluid()) particles.enable_fluid();
  const Grid g = gas.settings().grid;
  const Layout L = gas.layout();
  const index_t s = particles.count;
  const double* pos = particles.position.data();
  const double* radius = particles.radius.data();
  const double* u[3] = {gas.velocity[0].data(), gas.velocity[1].data(), gas.velocity[2].data()};
  const double* divtau[3] = {gas.stress_divergence[0].data(), gas.stress_divergence[1].data(),
                             gas.stress_divergence[2].data()};
  const double* eps = gas.volume_fraction.data();
  double* out_u = particles.fluid.velocity.data();
  double* out_eps = particles.fluid.volume_fraction.data();
  double* out_stress = particles.fluid.stress_force.data();
  for_each(s, [=](index_t i) {
    const double x = pos[i], y = pos[s + i], z = pos[2 * s + i];
    const double volume = 4.0 / 3.0 * M_PI * radius[i] * radius[i] * radius[i];
    for (int c = 0; c < 3; ++c) {
      out_u[c * s + i] = interpolate(u[c], L, g, c, x, y, z);
      out_stress[c * s + i] = volume * interpolate(divtau[c], L, g, c, x, y, z, true);
    }
    out_eps[i] = interpolate(eps, L, g, -1, x, y, z);
  });
}

}  // namespace fluidbed
