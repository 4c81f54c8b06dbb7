// Cell-centred storage with one ghost layer (design §3: decomposition from day one, periodicity
// is a ghost exchange). A direction holding a single cell (the third direction of a 2-D case)
// has no ghosts and no stencil. Face-centred quantities share the layout: face index i along d
// is the face on the low side of cell i, so the face on the high boundary (i = n_d) sits in the
// high ghost slot.
#pragma once
#include <array>
#include <vector>

#include "core/parallel.hpp"
#include "core/reduce.hpp"

namespace fluidbed {

struct Layout {
  std::array<index_t, 3> n{1, 1, 1};  // interior cells
  std::array<index_t, 3> g{0, 0, 0};  // ghost width (0 or 1)
  std::array<index_t, 3> e{1, 1, 1};  // extents including ghosts
  std::array<index_t, 3> s{1, 1, 1};  // strides, k fastest
  index_t offset = 0;                 // storage index of cell (0, 0, 0)
  index_t size = 1;

  static Layout of(const std::array<index_t, 3>& cells) {
    Layout L;
    for (int d = 0; d < 3; ++d) {
      L.n[d] = cells[d];
      L.g[d] = cells[d] > 1 ? 1 : 0;
      L.e[d] = cells[d] + 2 * L.g[d];
    }
    L.s = {L.e[1] * L.e[2], L.e[2], 1};
    L.offset = L.g[0] * L.s[0] + L.g[1] * L.s[1] + L.g[2];
    L.size = L.e[0] * L.e[1] * L.e[2];
    return L;
  }
  index_t at(index_t i, index_t j, index_t k) const { return offset + i * s[0] + j * s[1] + k; }
  index_t interior_count() const { return n[0] * n[1] * n[2]; }
  bool active(int d) const { return n[d] > 1; }
};

// Owning storage; kernels receive data() and the Layout by value.
struct Field {
  Layout layout;
  std::vector<double> values;

  Field() = default;
  explicit Field(const Layout& L, double v = 0.0) : layout(L), values(L.size, v) {}
  double* data() { return values.data(); }
  const double* data() const { return values.data(); }
  void fill(double v) {
    double* p = values.data();
    for_each(layout.size, [=](index_t q) { p[q] = v; });
  }
};

struct SumAcc {
  double value = 0.0;
  void merge(const SumAcc& o) { value += o.value; }
};

// Deterministic sum of body(i, j, k) over the interior cells.
template <class Body>
inline double interior_sum(const Layout& L, Body&& body) {
  const index_t n1 = L.n[1], n2 = L.n[2];
  return for_each_reduce<SumAcc>(L.n[0] * n1, [&](index_t row, SumAcc& acc) {
           const index_t i = row / n1, j = row % n1;
           double partial = 0.0;
           for (index_t k = 0; k < n2; ++k) partial += body(i, j, k);
           acc.value += partial;
         }).value;
}

// Lines of interior cells along the contiguous direction (z in 3-D, y when z holds a single
// cell, where the y stride is 1): the unit-stride inner loop of the hot kernels.
inline index_t line_count(const Layout& L) { return L.n[2] > 1 ? L.n[0] * L.n[1] : L.n[0]; }
inline index_t line_length(const Layout& L) { return L.n[2] > 1 ? L.n[2] : L.n[1]; }
inline index_t line_start(const Layout& L, index_t line) {
  return L.n[2] > 1 ? L.at(line / L.n[1], line % L.n[1], 0) : L.at(line, 0, 0);
}

// body(q) for every interior storage index q.
template <class Body>
inline void for_each_interior(const Layout& L, Body&& body) {
  const index_t len = line_length(L);
  for_each_run(line_count(L), len, [=](index_t line) {
    const index_t base = line_start(L, line);
    for (index_t m = 0; m < len; ++m) body(base + m);
  });
}

// Deterministic sum of body(q) over the interior storage indices.
template <class Body>
inline double interior_sum_q(const Layout& L, Body&& body) {
  const index_t len = line_length(L);
  return for_each_reduce<SumAcc>(line_count(L), [&](index_t line, SumAcc& acc) {
           const index_t base = line_start(L, line);
           double partial = 0.0;
           for (index_t m = 0; m < len; ++m) partial += body(base + m);
           acc.value += partial;
         }).value;
}

inline double interior_dot(const Layout& L, const double* a, const double* b) {
  return interior_sum_q(L, [=](index_t q) { return a[q] * b[q]; });
}

inline void interior_copy(const Layout& L, const double* from, double* to) {
  for_each_interior(L, [=](index_t q) { to[q] = from[q]; });
}

}  // namespace fluidbed
