#include "coupling/gas_sampling.hpp"

#include <cmath>
#include <stdexcept>

namespace fluidbed {

namespace {

// The two grid nodes bracketing coordinate x along one direction and the weight of the upper.
// Node m sits at origin + (m + offset) h; the nodes [first, last] are stored (in the block's
// ghosted layout at index m + shift). Periodic directions held whole wrap (period n);
// otherwise the nodes clamp at the ends (constant extrapolation in the half cell next to a
// wall; on a block the ends include the ghost layer facing a neighbour, filled by the gas).
struct Bracket {
  index_t lo, hi;
  double upper;
};

struct Axis {
  double origin, h, offset;
  index_t first, last, shift;
  bool wrap;
  index_t period;
};

// i modulo period in [0, period): a particle lies at most a period outside the box, so one
// add or subtract does; the division (tens of cycles, three times per particle) only beyond.
FLUIDBED_INLINE index_t wrapped(index_t i, index_t period) {
  if (i < 0) i += period;
  else if (i >= period) i -= period;
  if (i < 0 || i >= period) {
    i %= period;
    if (i < 0) i += period;
  }
  return i;
}

FLUIDBED_INLINE Bracket bracket(double x, const Axis& a) {
  if (a.first == a.last && !a.wrap) return {a.first + a.shift, a.first + a.shift, 0.0};
  const double s = (x - a.origin) / a.h - a.offset;
  index_t i = static_cast<index_t>(std::floor(s));
  double t = s - static_cast<double>(i);
  if (a.wrap) {
    i = wrapped(i, a.period);
    return {i, i + 1 == a.period ? 0 : i + 1, t};
  }
  if (i < a.first) return {a.first + a.shift, a.first + a.shift, 0.0};
  if (i >= a.last) return {a.last + a.shift, a.last + a.shift, 0.0};
  return {i + a.shift, i + 1 + a.shift, t};
}

// The axis of direction d for a field on the faces normal to `face` (-1: cell centres). With
// interior_only, the boundary faces of a bounded direction are skipped (their values are set by
// boundary conditions, e.g. div(tau) is zero there) and the nearest interior face is used.
Axis axis_of(const Grid& g, const GridBlock& block, int d, int face, bool interior_only) {
  const double h = g.spacing(d);
  const index_t n = block.layout().n[d];
  const bool whole_periodic = g.box.periodic[d] && !block.cut(d);
  const bool wall_lo = block.wall(d, false), wall_hi = block.wall(d, true);
  const double origin = block.cut(d) ? g.box.lo[d] + static_cast<double>(block.first_cell()[d]) * h : g.box.lo[d];
  if (g.cells[d] == 1) return {origin, h, 0.0, 0, 0, 0, false, 1};
  if (d != face) {  // cell centres: the ghost cell facing a rank is a node
    if (whole_periodic) return {origin, h, 0.5, 0, n - 1, 0, true, n};
    return {origin, h, 0.5, wall_lo ? 0 : -1, wall_hi ? n - 1 : n, 0, false, n};
  }
  if (whole_periodic) return {origin, h, 0.0, 0, n - 1, 0, true, n};
  if (interior_only) {
    if (wall_lo)  // nodes from face 1, counted from it as on one process
      return {g.box.lo[d] + h + (block.cut(d) ? static_cast<double>(block.first_cell()[d]) * h : 0.0), h, 0.0, 0,
              (wall_hi ? n - 1 : n) - 1, 1, false, n};
    return {origin, h, 0.0, -1, wall_hi ? n - 1 : n, 0, false, n};
  }
  return {origin, h, 0.0, wall_lo ? 0 : -1, n, 0, false, n};
}

struct Axes {
  Axis axis[3];
};

// Trilinear interpolation of a field stored with Layout L (interior index (i, j, k) at
// L.at(i, j, k)) from the brackets of the point along each direction.
FLUIDBED_INLINE double interpolate(const double* field, const Layout& L, const Bracket& bx, const Bracket& by,
                                   const Bracket& bz) {
  const Bracket b[3] = {bx, by, bz};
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

FLUIDBED_INLINE double interpolate(const double* field, const Layout& L, const Axes& axes, double x, double y,
                                   double z) {
  return interpolate(field, L, bracket(x, axes.axis[0]), bracket(y, axes.axis[1]), bracket(z, axes.axis[2]));
}

}  // namespace

// Along each direction d the fields sit on three kinds of nodes: the cell centres (eps_f, and
// every component other than d), the faces normal to d (u_d) and their interior ones (div(tau)_d):
// each particle's bracket along d is found once per kind, not once per field.
void sample_gas(const GasSolver& gas, ParticleStore& particles) {
  if (!particles.has_fluid()) particles.enable_fluid();
  const Grid g = gas.settings().grid;
  const GridBlock& block = gas.block();
  const Layout L = gas.layout();
  Axis centre[3], face[3], interior_face[3];
  for (int d = 0; d < 3; ++d) {
    centre[d] = axis_of(g, block, d, -1, false);
    face[d] = axis_of(g, block, d, d, false);
    interior_face[d] = axis_of(g, block, d, d, true);
  }
  const index_t s = particles.count;
  const double* pos = particles.position.data();
  const double* radius = particles.radius.data();
  const std::uint8_t* ghost = particles.ghost.empty() ? nullptr : particles.ghost.data();
  const double* u[3] = {gas.velocity[0].data(), gas.velocity[1].data(), gas.velocity[2].data()};
  const double* divtau[3] = {gas.stress_divergence[0].data(), gas.stress_divergence[1].data(),
                             gas.stress_divergence[2].data()};
  const double* eps = gas.volume_fraction.data();
  double* out_u = particles.fluid.velocity.data();
  double* out_eps = particles.fluid.volume_fraction.data();
  double* out_stress = particles.fluid.stress_force.data();
  // A 2-D gas (one cell along z) never solves u_z nor div(tau)_z: both stay zero, as do the
  // samples, without the two interpolations.
  const int sampled = L.active(2) ? 3 : 2;
  for_each(s, [=](index_t i) {
    if (ghost != nullptr && ghost[i]) {  // a ghost row: its owner samples it; a quiet gas here
      for (int c = 0; c < 3; ++c) out_u[c * s + i] = out_stress[c * s + i] = 0.0;
      out_eps[i] = 1.0;
      return;
    }
    const double x[3] = {pos[i], pos[s + i], pos[2 * s + i]};
    Bracket at_centre[3], at_face[3], at_interior_face[3];
    for (int d = 0; d < 3; ++d) {
      at_centre[d] = bracket(x[d], centre[d]);
      at_face[d] = bracket(x[d], face[d]);
      at_interior_face[d] = bracket(x[d], interior_face[d]);
    }
    const double volume = 4.0 / 3.0 * M_PI * radius[i] * radius[i] * radius[i];
    for (int c = sampled; c < 3; ++c) out_u[c * s + i] = out_stress[c * s + i] = 0.0;
    for (int c = 0; c < sampled; ++c) {
      const Bracket& bx = c == 0 ? at_face[0] : at_centre[0];
      const Bracket& by = c == 1 ? at_face[1] : at_centre[1];
      const Bracket& bz = c == 2 ? at_face[2] : at_centre[2];
      out_u[c * s + i] = interpolate(u[c], L, bx, by, bz);
      const Bracket& sx = c == 0 ? at_interior_face[0] : at_centre[0];
      const Bracket& sy = c == 1 ? at_interior_face[1] : at_centre[1];
      const Bracket& sz = c == 2 ? at_interior_face[2] : at_centre[2];
      out_stress[c * s + i] = volume * interpolate(divtau[c], L, sx, sy, sz);
    }
    out_eps[i] = interpolate(eps, L, at_centre[0], at_centre[1], at_centre[2]);
  });
}

void sample_mean_diameter(const GasSolver& gas, const Field& solid_volume, const Field& solid_surface,
                          ParticleStore& particles) {
  if (particles.fluid.mean_diameter.size() != static_cast<std::size_t>(particles.count))
    throw std::logic_error("sample_mean_diameter: the store keeps no mean diameters (not marked polydisperse)");
  const Grid g = gas.settings().grid;
  const GridBlock& block = gas.block();
  const Layout L = gas.layout();
  Axes cells;
  for (int d = 0; d < 3; ++d) cells.axis[d] = axis_of(g, block, d, -1, false);
  const index_t s = particles.count;
  const double* pos = particles.position.data();
  const double* radius = particles.radius.data();
  const double* volume = solid_volume.data();
  const double* surface = solid_surface.data();
  double* out = particles.fluid.mean_diameter.data();
  const std::uint8_t* ghost = particles.ghost.empty() ? nullptr : particles.ghost.data();
  for_each(s, [=](index_t i) {
    if (ghost != nullptr && ghost[i]) {  // its owner samples it; its own size here
      out[i] = 2.0 * radius[i];
      return;
    }
    const double x = pos[i], y = pos[s + i], z = pos[2 * s + i];
    const double area = interpolate(surface, L, cells, x, y, z);
    const double mean = interpolate(volume, L, cells, x, y, z) / area;
    out[i] = area > 0.0 && std::isfinite(mean) && mean > 0.0 ? mean : 2.0 * radius[i];
  });
}

}  // namespace fluidbed
