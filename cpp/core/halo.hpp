// Ghost-layer fill. Each side of each direction has a rule: periodic (the ghost exchange of a
// one-block decomposition), even (zero normal gradient: Neumann, slip, outflow), odd (zero value
// on the boundary face: Dirichlet, no-slip), or keep (the caller owns the slot, e.g. the normal
// velocity on a boundary face). Directions are filled one after another over the full extent of
// the others, so edge and corner ghosts are consistent.
#pragma once
#include <array>
#include <cstdint>

#include "core/field.hpp"
#include "core/parallel.hpp"

namespace fluidbed {

enum class Halo : std::uint8_t { periodic, even, odd, keep };

struct HaloRules {
  std::array<Halo, 3> lo{Halo::periodic, Halo::periodic, Halo::periodic};
  std::array<Halo, 3> hi{Halo::periodic, Halo::periodic, Halo::periodic};
};

// body(col) for every line along d over the full extent (ghosts included) of the other two
// directions, col pointing at the line's interior cell 0 (stride L.s[d] along it). parallel =
// false runs the loop on the calling thread (small coarse grids, where a parallel region costs
// more than the work).
template <class Body>
inline void for_each_line_along(double* p, const Layout& L, int d, bool parallel, Body&& body) {
  const int a = (d + 1) % 3, b = (d + 2) % 3;
  const index_t ea = L.e[a], eb = L.e[b], ga = L.g[a], gb = L.g[b];
  const index_t sa = L.s[a], sb = L.s[b];
  double* origin = p + L.offset;
  auto line = [=](index_t q) { body(origin + (q / eb - ga) * sa + (q % eb - gb) * sb); };
  if (parallel)
    for_each(ea * eb, line);
  else
    for (index_t q = 0; q < ea * eb; ++q) line(q);
}

// One direction d of fill_halo: the ghosts of both sides of d over the full extent of the
// other two directions. A decomposed block (core/grid_block.hpp) calls it per direction, with
// `keep` on the sides a neighbour rank fills.
inline void fill_halo_direction(double* p, const Layout& L, int d, Halo lo, Halo hi, bool parallel = true) {
  if (L.g[d] == 0 || (lo == Halo::keep && hi == Halo::keep)) return;
  const index_t sd = L.s[d], n = L.n[d];
  for_each_line_along(p, L, d, parallel, [=](double* col) {
    switch (lo) {
      case Halo::periodic: col[-sd] = col[(n - 1) * sd]; break;
      case Halo::even: col[-sd] = col[0]; break;
      case Halo::odd: col[-sd] = -col[0]; break;
      case Halo::keep: break;
    }
    switch (hi) {
      case Halo::periodic: col[n * sd] = col[0]; break;
      case Halo::even: col[n * sd] = col[(n - 1) * sd]; break;
      case Halo::odd: col[n * sd] = -col[(n - 1) * sd]; break;
      case Halo::keep: break;
    }
  });
}

inline void fill_halo(double* p, const Layout& L, const HaloRules& rules, bool parallel = true) {
  for (int d = 0; d < 3; ++d) fill_halo_direction(p, L, d, rules.lo[d], rules.hi[d], parallel);
}

// One direction d of fold_halo: each ghost value of the sides whose rule is not `keep` is added
// back (with the rule's sign) to the cell it was copied from and zeroed; `keep` sides are left.
inline void fold_halo_direction(double* p, const Layout& L, int d, Halo lo, Halo hi, bool parallel = true) {
  if (L.g[d] == 0 || (lo == Halo::keep && hi == Halo::keep)) return;
  const index_t sd = L.s[d], n = L.n[d];
  for_each_line_along(p, L, d, parallel, [=](double* col) {
    const double glo = col[-sd], ghi = col[n * sd];
    switch (lo) {
      case Halo::periodic: col[(n - 1) * sd] += glo; break;
      case Halo::even: col[0] += glo; break;
      case Halo::odd: col[0] -= glo; break;
      case Halo::keep: break;
    }
    switch (hi) {
      case Halo::periodic: col[0] += ghi; break;
      case Halo::even: col[(n - 1) * sd] += ghi; break;
      case Halo::odd: col[(n - 1) * sd] -= ghi; break;
      case Halo::keep: break;
    }
    if (lo != Halo::keep) col[-sd] = 0.0;
    if (hi != Halo::keep) col[n * sd] = 0.0;
  });
}

// Adjoint of fill_halo (same rules): each ghost value is added back (with the rule's sign) to
// the interior cell it was copied from, directions in reverse order, and the ghosts are zeroed.
// Restriction in the multigrid is the adjoint of an interpolation that reads ghosts, so it needs
// this to stay the exact transpose.
inline void fold_halo(double* p, const Layout& L, const HaloRules& rules, bool parallel = true) {
  for (int d = 2; d >= 0; --d) fold_halo_direction(p, L, d, rules.lo[d], rules.hi[d], parallel);
}

}  // namespace fluidbed
