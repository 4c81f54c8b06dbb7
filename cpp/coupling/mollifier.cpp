#include "coupling/mollifier.hpp"

#include "coupling/tensor_kernel.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace fluidbed {

namespace {

// Eq. 17: the quartic B-spline of the scaled distance s = |x| / delta (support s <= 2.5).
FLUIDBED_INLINE double zeta(double s) {
  if (s <= 0.5) {
    const double s2 = s * s;
    return 0.25 * s2 * s2 - 0.625 * s2 + 115.0 / 192.0;
  }
  if (s <= 1.5) {
    const double s2 = s * s;
    return -s2 * s2 / 6.0 + 5.0 / 6.0 * s2 * s - 1.25 * s2 + 5.0 / 24.0 * s + 55.0 / 96.0;
  }
  if (s <= 2.5) {
    const double r = 2.5 - s;
    const double r2 = r * r;
    return r2 * r2 / 24.0;
  }
  return 0.0;
}

constexpr double kernel_support = 2.5;     // in units of delta
constexpr double spline_knots[2] = {0.5, 1.5};  // interior knots of Eq. 17
constexpr int max_gauss_points = 16;

// Gauss-Legendre nodes and weights on [-1, 1] (Newton iteration on P_n).
struct GaussRule {
  int points = 0;
  std::array<double, max_gauss_points> node{}, weight{};
  explicit GaussRule(int n) : points(n) {
    for (int i = 0; i < n; ++i) {
      double x = std::cos(M_PI * (i + 0.75) / (n + 0.5));
      double dp = 1.0;
      for (int it = 0; it < 100; ++it) {
        double p0 = 1.0, p1 = x;
        for (int k = 2; k <= n; ++k) {
          const double p2 = ((2 * k - 1) * x * p1 - (k - 1) * p0) / k;
          p0 = p1;
          p1 = p2;
        }
        if (n == 1) p1 = x, p0 = 1.0;
        dp = n * (x * p1 - p0) / (x * x - 1.0);
        const double step = p1 / dp;
        x -= step;
        if (std::abs(step) < 1e-16) break;
      }
      node[i] = x;
      weight[i] = 2.0 / ((1.0 - x * x) * dp * dp);
    }
  }
};

// Quadrature of [lo, hi] split at the breakpoints that fall inside it (where the integrand has
// a kink in a high derivative), each piece cut into `pieces` equal parts with `rule` on each:
// calls visit(x, w). Breakpoints need not be sorted; at most 8.
template <class Visit>
FLUIDBED_INLINE void piecewise_gauss(double lo, double hi, const double* breaks, int break_count,
                                     int pieces, const GaussRule& rule, Visit&& visit) {
  if (!(hi > lo)) return;
  double edge[10];  // lo, up to 8 breakpoints, hi
  int edges = 0;
  edge[edges++] = lo;
  for (int b = 0; b < break_count; ++b)
    if (breaks[b] > lo && breaks[b] < hi) edge[edges++] = breaks[b];
  edge[edges++] = hi;
  for (int a = 2; a < edges - 1; ++a)  // insertion sort of the (at most 8) interior edges
    for (int b = a; b > 1 && edge[b] < edge[b - 1]; --b) {
      const double swap = edge[b];
      edge[b] = edge[b - 1];
      edge[b - 1] = swap;
    }
  for (int e = 0; e + 1 < edges; ++e) {
    const double width = (edge[e + 1] - edge[e]) / pieces;
    for (int q = 0; q < pieces; ++q) {
      const double centre = edge[e] + (q + 0.5) * width;
      for (int g = 0; g < rule.points; ++g)
        visit(centre + 0.5 * width * rule.node[g], 0.5 * width * rule.weight[g]);
    }
  }
}

// Points where a line at squared distance rho2 from the particle crosses the spline knots.
FLUIDBED_INLINE int knot_crossings(double rho2, double* out) {
  int n = 0;
  for (double b : spline_knots)
    if (b * b > rho2) {
      const double t = std::sqrt(b * b - rho2);
      out[n++] = -t;
      out[n++] = t;
    }
  return n;
}

// Cell coordinate of x along a direction with n cells of size h from lo, and the offset inside
// the cell (in [0, 1]); periodic coordinates wrap, walled ones clamp to the box.
FLUIDBED_INLINE std::int32_t locate(double x, double lo, double inverse_h, std::int32_t n,
                                    bool periodic, double& offset) {
  const double u = (x - lo) * inverse_h;
  auto c = static_cast<std::int32_t>(std::floor(u));
  double f = u - c;
  if (periodic) {
    if (c < 0 || c >= n) {  // a division only for the rare centre beyond the box
      c %= n;
      if (c < 0) c += n;
    }
  } else if (c < 0) {
    c = 0;
    f = 0.0;
  } else if (c >= n) {
    c = n - 1;
    f = 1.0;
  }
  offset = f < 0.0 ? 0.0 : (f > 1.0 ? 1.0 : f);
  return c;
}

// A particle's merged weights as the lists weights() returns, cells of zero weight left out.
void nonzero_weights(const std::map<std::int64_t, double>& merged, std::vector<std::int64_t>& cell,
                     std::vector<double>& gamma) {
  cell.clear();
  gamma.clear();
  for (const auto& [index, value] : merged) {
    if (value == 0.0) continue;
    cell.push_back(index);
    gamma.push_back(value);
  }
}

// Map a cell coordinate beyond the box into it: periodic image, or mirror cell at a wall
// (repeated for stencils wider than the box).
std::int32_t fold_into_box(std::int64_t m, std::int64_t n, bool periodic) {
  if (periodic) return static_cast<std::int32_t>(((m % n) + n) % n);
  while (m < 0 || m >= n) m = m < 0 ? -1 - m : 2 * n - 1 - m;
  return static_cast<std::int32_t>(m);
}

}  // namespace

Mollifier::Mollifier(const Grid& grid, double kernel_width)
    : Mollifier(grid, kernel_width, MollifierSettings{}) {}

// reach(d) is ceil(r) for a support of r cells (whole-cell table; the mirrored one reaches no
// further), and ceil(r + e) <= ceil(r) + 1 for the rounding e of another grid's spacing.
int Mollifier::reach_bound(double kernel_width, double spacing) {
  return static_cast<int>(std::ceil(kernel_support * kernel_width / spacing)) + 1;
}

Mollifier::Mollifier(const Grid& grid, double kernel_width, const MollifierSettings& settings)
    : grid_(grid), kernel_width_(kernel_width), settings_(settings) {
  // delta = dx, the paper's choice (§3.2), when no width is given.
  if (kernel_width == 0.0 && grid.cells[0] >= 1) kernel_width_ = kernel_width = grid.spacing(0);
  if (!(kernel_width > 0.0) || !std::isfinite(kernel_width))
    throw std::invalid_argument("kernel_width must be positive and finite (0 selects the "
                                "spacing along x), got " + std::to_string(kernel_width));
  for (int d = 0; d < 3; ++d)
    if (grid.cells[d] < 1 || !(grid.box.length[d] > 0.0))
      throw std::invalid_argument("the grid needs at least one cell and a positive length along "
                                  "every direction");
  if (settings.outer_points < 1 || settings.outer_points > max_gauss_points ||
      settings.inner_points < 1 || settings.inner_points > max_gauss_points ||
      settings.outer_subintervals < 1 || settings.table_intervals < 0)
    throw std::invalid_argument("quadrature points must lie in [1, 16], subintervals >= 1");

  cell_volume_ = 1.0;
  for (int d = 0; d < 3; ++d) {
    cell_volume_ *= grid.spacing(d);
    folded_[d] = grid.cells[d] == 1;
  }
  if (tensor())
    build_tensor_lines();
  else
    build_radial_table();
  build_tiles();
}

// The tensor kernel needs no table: per direction, the radius in cells and the cells a particle
// reaches (coupling/tensor_kernel.hpp).
void Mollifier::build_tensor_lines() {
  const double delta_t = kernel_width_ * tensor_width_ratio;
  mirrored_ = false;
  intervals_ = 0;
  slot_total_ = 1;
  for (int d = 0; d < 3; ++d) {
    nodes_[d] = 1;
    slots_[d] = 1;
    reach_[d] = 0;
    if (!folded_[d]) {
      tensor_radius_[d] = tensor_support * delta_t / grid_.spacing(d);
      delta_per_cell_[d] = grid_.spacing(d) / delta_t;
      const TensorLine line(tensor_radius_[d]);
      slots_[d] = line.count;
      reach_[d] = std::max(-line.lowest, line.highest);
    }
    span_[d] = 2 * reach_[d] + 1;
    slot_total_ *= slots_[d];
    if (slots_[d] > tensor_max_line || slot_total_ > mollifier_max_slots)
      throw std::invalid_argument("kernel_width " + std::to_string(kernel_width_) + " reaches more than " +
                                  std::to_string(tensor_max_line) + " cells along a direction (or " +
                                  std::to_string(mollifier_max_slots) +
                                  " cells in all) per particle; use a smaller kernel or coarser cells");
  }
}

// The radial kernel's table of cell integrals on a lattice of in-cell offsets, and the maps of
// its slots onto cells and onto a cell's stencil.
void Mollifier::build_radial_table() {
  const Grid& grid = grid_;
  const double kernel_width = kernel_width_;
  const MollifierSettings& settings = settings_;
  bool any_single = false;
  slot_total_ = 1;
  for (int d = 0; d < 3; ++d) {
    const double reach = kernel_support * kernel_width / grid.spacing(d);  // in cells
    // Cells [a, a + 1) met by the support (g - reach, g + reach) for an offset g in [0, 1/2].
    offset_min_[d] = static_cast<int>(std::floor(-reach - 1.0)) + 1;
    offset_max_[d] = static_cast<int>(std::ceil(0.5 + reach)) - 1;
    any_single = any_single || folded_[d];
  }
  intervals_ = settings.table_intervals > 0 ? settings.table_intervals : (any_single ? 64 : 16);
  // Without mirroring the table spans the whole cell, [0, 1] per direction, and its rows are in
  // stencil order (the fastest scatter); mirroring keeps it to [0, 1/2] and 1/8 of the memory in
  // 3-D. Mirror only where the whole-cell table would exceed 16 MiB.
  double full_bytes = sizeof(float);
  for (int d = 0; d < 3; ++d)
    if (!folded_[d])
      full_bytes *= double(2 * intervals_ + 1) *
                    double(2 * std::max(-offset_min_[d], offset_max_[d]) + 1);
  mirrored_ = settings.mirror < 0 ? full_bytes > 16.0 * 1024 * 1024 : settings.mirror > 0;
  for (int d = 0; d < 3; ++d) {
    if (!mirrored_) {
      const int reach = std::max(-offset_min_[d], offset_max_[d]);
      offset_min_[d] = -reach;
      offset_max_[d] = reach;
    }
    slots_[d] = folded_[d] ? 1 : offset_max_[d] - offset_min_[d] + 1;
    slot_total_ *= slots_[d];
    // A single cell (periodic, or between two walls) receives every image: the weight along
    // that direction is the integral over the whole line, independent of where the particle sits.
    nodes_[d] = folded_[d] ? 1 : (mirrored_ ? intervals_ : 2 * intervals_) + 1;
  }
  // (the mirrored table's scatter weighs a z line of slots at a time on the stack)
  if (slot_total_ > mollifier_max_slots || (mirrored_ && slots_[2] > mollifier_line_slots))
    throw std::invalid_argument("kernel_width " + std::to_string(kernel_width) +
                                " reaches more than " + std::to_string(mollifier_max_slots) +
                                " cells per particle (or, with the mirrored table, " +
                                std::to_string(mollifier_line_slots) + " along z); use a smaller kernel, "
                                "coarser cells or the whole-cell table (mirror = 0)");

  for (int d = 0; d < 3; ++d) {
    const std::int64_t n = grid.cells[d];
    target_[d].assign(static_cast<std::size_t>(2 * n * slots_[d]), 0);
    for (int flip = 0; flip < 2; ++flip)
      for (std::int64_t c = 0; c < n; ++c)
        for (int s = 0; s < slots_[d]; ++s) {
          const int a = folded_[d] ? 0 : offset_min_[d] + s;
          target_[d][static_cast<std::size_t>((flip * n + c) * slots_[d] + s)] =
              fold_into_box(c + (flip ? -a : a), n, grid.box.periodic[d]);
        }
  }

  index_t stencil_total = 1;
  for (int d = 0; d < 3; ++d) {
    reach_[d] = folded_[d] ? 0 : std::max(-offset_min_[d], offset_max_[d]);
    span_[d] = 2 * reach_[d] + 1;
    stencil_total *= span_[d];
    stencil_index_[d].assign(static_cast<std::size_t>(2 * slots_[d]), 0);
    for (int flip = 0; flip < 2; ++flip)
      for (int s = 0; s < slots_[d]; ++s) {
        const int a = folded_[d] ? 0 : offset_min_[d] + s;
        stencil_index_[d][static_cast<std::size_t>(flip * slots_[d] + s)] =
            reach_[d] + (flip ? -a : a);
      }
  }
  if (stencil_total > mollifier_max_stencil)
    throw std::invalid_argument("kernel_width " + std::to_string(kernel_width) +
                                " reaches too many cells per particle; use a smaller kernel");

  // Table of raw cell integrals on the lattice of in-cell offsets g (node spacing 1/(2 intervals)),
  // over [0, 1/2] per direction, or over [0, 1] for the whole-cell table. A whole-cell table is
  // filled from its half-cell nodes by the reflection W(a, g) = W(-a, 1 - g): the quadrature nodes
  // are mirror images, so this is the same number to round-off, at 1/4 (2-D) or 1/8 (3-D) of the cost.
  const auto start = std::chrono::steady_clock::now();
  const index_t node_count = index_t(nodes_[0]) * nodes_[1] * nodes_[2];
  // Built in double, stored in single precision: a relative rounding of 6e-8, far below the
  // interpolation error, and half the memory traffic of the scatter (bandwidth bound in 3-D).
  std::vector<double> table_double(static_cast<std::size_t>(node_count * slot_total_), 0.0);
  table_sum_.assign(static_cast<std::size_t>(node_count), 0.0);
  double* table = table_double.data();
  double* table_sum = table_sum_.data();
  const index_t slots = slot_total_;
  const std::array<int, 3> nodes = nodes_;
  const std::array<int, 3> slot = slots_;
  const int half = intervals_;
  const double node_step = 0.5 / intervals_;
  auto node_coordinates = [&](index_t node, index_t m[3]) {
    m[0] = node / (index_t(nodes[1]) * nodes[2]);
    m[1] = (node / nodes[2]) % nodes[1];
    m[2] = node % nodes[2];
  };
  for_each(node_count, [&](index_t node) {
    index_t m[3];
    node_coordinates(node, m);
    if (m[0] > half || m[1] > half || m[2] > half) return;  // filled by reflection below
    const double g[3] = {m[0] * node_step, m[1] * node_step, m[2] * node_step};
    cell_integrals(g, settings_, table + node * slots);
  });
  for_each(node_count, [&](index_t node) {
    index_t m[3];
    node_coordinates(node, m);
    if (!(m[0] > half || m[1] > half || m[2] > half)) return;
    bool flip[3];
    index_t source[3];
    for (int d = 0; d < 3; ++d) {
      flip[d] = m[d] > half;
      source[d] = flip[d] ? 2 * half - m[d] : m[d];
    }
    const double* from = table + ((source[0] * nodes[1] + source[1]) * nodes[2] + source[2]) * slots;
    double* to = table + node * slots;
    index_t s = 0;
    for (int sx = 0; sx < slot[0]; ++sx)
      for (int sy = 0; sy < slot[1]; ++sy)
        for (int sz = 0; sz < slot[2]; ++sz, ++s) {
          const int fx = flip[0] ? slot[0] - 1 - sx : sx;  // offsets -R..R: a -> -a
          const int fy = flip[1] ? slot[1] - 1 - sy : sy;
          const int fz = flip[2] ? slot[2] - 1 - sz : sz;
          to[s] = from[(index_t(fx) * slot[1] + fy) * slot[2] + fz];
        }
  });
  table_.assign(table_double.size(), 0.0f);
  float* stored = table_.data();
  // The Eq. 19 denominator from the stored values, so that the normalisation stays exact.
  for_each(node_count, [&](index_t node) {
    double sum = 0.0;
    for (index_t s = 0; s < slots; ++s) {
      stored[node * slots + s] = static_cast<float>(table[node * slots + s]);
      sum += static_cast<double>(stored[node * slots + s]);
    }
    table_sum[node] = sum;
  });
  build_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void Mollifier::build_tiles() {
  const Grid& grid = grid_;
  // Tiles for the coloured scatter, along every direction that holds two or more: tiles of
  // equal parity along all directions are >= 2 * reach apart along one, so their writes never
  // overlap. A periodic direction needs an even tile count (the last tile meets the first).
  // Each tile's buffer overhangs it by the reach on both sides, and the overhang is folded into
  // the field once per tile: tiles are widened (2x or 4x) while at least 8 remain along the
  // direction and the buffer stays within 4096 cells (a cache's worth), directions with the
  // most tiles first.
  std::array<index_t, 3> width{}, margin{};
  for (int d = 0; d < 3; ++d) {
    margin[d] = 2 * reach_[d];  // 0 where a single cell folds
    width[d] = folded_[d] || grid.cells[d] < 2 * margin[d] ? grid.cells[d] : margin[d];
  }
  auto buffer_cells = [&](int widened, index_t candidate) {
    index_t cells = 1;
    for (int d = 0; d < 3; ++d) cells *= (d == widened ? candidate : width[d]) + margin[d];
    return cells;
  };
  std::array<int, 3> order{0, 1, 2};
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return grid.cells[a] / width[a] > grid.cells[b] / width[b];
  });
  for (int d : order)
    for (int widen : {4, 2}) {
      const index_t candidate = margin[d] * widen;
      if (!folded_[d] && grid.cells[d] / candidate >= 8 && buffer_cells(d, candidate) <= 4096) {
        width[d] = candidate;
        break;
      }
    }
  for (int d = 0; d < 3; ++d) {
    auto t = static_cast<int>(grid.cells[d] / width[d]);
    if (grid.box.periodic[d] && t % 2 == 1) --t;
    tiles_[d] = t < 2 ? 1 : t;
    // tile t spans [edge[t], edge[t + 1]), the remainder spread over the tiles
    tile_edge_[d].resize(static_cast<std::size_t>(tiles_[d] + 1));
    index_t widest = 0;
    for (int k = 0; k <= tiles_[d]; ++k) {
      tile_edge_[d][static_cast<std::size_t>(k)] = static_cast<std::int32_t>(k * grid.cells[d] / tiles_[d]);
      if (k > 0) widest = std::max<index_t>(widest, tile_edge_[d][k] - tile_edge_[d][k - 1]);
    }
    // a tile's buffer: the widest tile and the stencil's overhang, unfolded; unfold_[d][u] is the
    // cell in the box of unfolded coordinate u - reach (periodic image or mirror cell)
    // (+1 along the contiguous direction for the tensor kernel's lines of 8 cells, from -reach)
    const bool contiguous = d == (folded_[2] ? 1 : 2);
    buffer_extent_[d] = widest + margin[d] + (tensor() && contiguous && !folded_[d] ? 1 : 0);
    unfold_[d].resize(static_cast<std::size_t>(grid.cells[d] + margin[d]));
    for (index_t u = 0; u < grid.cells[d] + margin[d]; ++u)
      unfold_[d][static_cast<std::size_t>(u)] = fold_into_box(u - reach_[d], grid.cells[d], grid.box.periodic[d]);
  }
}

void Mollifier::cell_integrals(const double g[3], const MollifierSettings& quadrature,
                               double* slots) const {
  const GaussRule outer(quadrature.outer_points);
  const GaussRule inner(quadrature.inner_points);
  const int pieces = quadrature.outer_subintervals;
  double h[3], p[3];
  for (int d = 0; d < 3; ++d) {
    h[d] = grid_.spacing(d) / kernel_width_;  // cell size in units of delta
    p[d] = folded_[d] ? 0.0 : g[d] * h[d];    // particle inside its cell, units of delta
  }
  // Cell range along d for slot s, relative to the particle (a folded direction: the whole line).
  auto range = [&](int d, int s, double& lo, double& hi) {
    if (folded_[d]) {
      lo = -kernel_support;
      hi = kernel_support;
      return;
    }
    const int a = offset_min_[d] + s;
    lo = a * h[d] - p[d];
    hi = (a + 1) * h[d] - p[d];
  };
  const index_t total = slot_total_;
  for (index_t s = 0; s < total; ++s) slots[s] = 0.0;
  const double support2 = kernel_support * kernel_support;
  const double x_breaks[4] = {-spline_knots[1], -spline_knots[0], spline_knots[0], spline_knots[1]};
  for (int sx = 0; sx < slots_[0]; ++sx) {
    double x_lo, x_hi;
    range(0, sx, x_lo, x_hi);
    x_lo = std::max(x_lo, -kernel_support);
    x_hi = std::min(x_hi, kernel_support);
    piecewise_gauss(x_lo, x_hi, x_breaks, 4, pieces, outer, [&](double x, double wx) {
      const double y_max = std::sqrt(std::max(0.0, support2 - x * x));
      double y_breaks[4];
      const int ny = knot_crossings(x * x, y_breaks);
      for (int sy = 0; sy < slots_[1]; ++sy) {
        double y_lo, y_hi;
        range(1, sy, y_lo, y_hi);
        y_lo = std::max(y_lo, -y_max);
        y_hi = std::min(y_hi, y_max);
        double* row = slots + (index_t(sx) * slots_[1] + sy) * slots_[2];
        piecewise_gauss(y_lo, y_hi, y_breaks, ny, pieces, outer, [&](double y, double wy) {
          const double rho2 = x * x + y * y;
          const double z_max = std::sqrt(std::max(0.0, support2 - rho2));
          double z_breaks[4];
          const int nz = knot_crossings(rho2, z_breaks);
          const double wxy = wx * wy;
          for (int sz = 0; sz < slots_[2]; ++sz) {
            double z_lo, z_hi;
            range(2, sz, z_lo, z_hi);
            z_lo = std::max(z_lo, -z_max);
            z_hi = std::min(z_hi, z_max);
            double line = 0.0;
            // Along z the integrand is smooth between knot crossings: Gauss is spectral there.
            piecewise_gauss(z_lo, z_hi, z_breaks, nz, 1, inner, [&](double z, double wz) {
              line += wz * zeta(std::sqrt(rho2 + z * z));
            });
            row[sz] += wxy * line;
          }
        });
      }
    });
  }
}

template <int Components>
void Mollifier::scatter_components(index_t count, const double* position, index_t stride,
                                   const double* quantity, double* out) const {
  const index_t cells = grid_.cell_count();
  // Plain views for the kernels (design §3).
  const float* table = table_.data();
  const double* table_sum = table_sum_.data();
  const std::int32_t* stencil_index[3] = {stencil_index_[0].data(), stencil_index_[1].data(),
                                          stencil_index_[2].data()};
  const std::int32_t n[3] = {static_cast<std::int32_t>(grid_.cells[0]),
                             static_cast<std::int32_t>(grid_.cells[1]),
                             static_cast<std::int32_t>(grid_.cells[2])};
  const double lo[3] = {grid_.box.lo[0], grid_.box.lo[1], grid_.box.lo[2]};
  const double inverse_h[3] = {1.0 / grid_.spacing(0), 1.0 / grid_.spacing(1),
                               1.0 / grid_.spacing(2)};
  const bool periodic[3] = {grid_.box.periodic[0], grid_.box.periodic[1], grid_.box.periodic[2]};
  const bool folded[3] = {folded_[0], folded_[1], folded_[2]};
  const int slot[3] = {slots_[0], slots_[1], slots_[2]};
  const int span[3] = {span_[0], span_[1], span_[2]};
  const int stencil = span_[0] * span_[1] * span_[2];
  const int node[3] = {nodes_[0], nodes_[1], nodes_[2]};
  const index_t slots = slot_total_;
  const double node_scale = 2.0 * intervals_;
  const index_t last_interval = (mirrored_ ? intervals_ : 2 * intervals_) - 1;
  const bool mirrored = mirrored_;
  const int tiles[3] = {tiles_[0], tiles_[1], tiles_[2]};
  const std::int32_t* tile_edge[3] = {tile_edge_[0].data(), tile_edge_[1].data(), tile_edge_[2].data()};

  for_each(Components * cells, [&](index_t c) { out[c] = 0.0; });

  // Counting sort of the particles by cell, stable in particle index: the order in which a cell
  // receives its contributions is then fixed, whatever the thread count.
  Workspace& w = workspace_;
  w.cell_of.resize(static_cast<std::size_t>(count));
  w.member.resize(static_cast<std::size_t>(count));
  w.cell_start.assign(static_cast<std::size_t>(cells + 1), 0);
  std::int32_t* cell_of = w.cell_of.data();
  for_each(count, [&](index_t p) {
    std::int32_t c[3];
    for (int d = 0; d < 3; ++d) {
      double f;
      c[d] = locate(position[d * stride + p], lo[d], inverse_h[d], n[d], periodic[d], f);
    }
    cell_of[p] = static_cast<std::int32_t>((index_t(c[0]) * n[1] + c[1]) * n[2] + c[2]);
  });
  index_t* cell_start = w.cell_start.data();
  for (index_t p = 0; p < count; ++p) ++cell_start[cell_of[p] + 1];
  for (index_t c = 0; c < cells; ++c) cell_start[c + 1] += cell_start[c];
  w.fill.assign(w.cell_start.begin(), w.cell_start.end() - 1);
  index_t* fill = w.fill.data();
  std::int32_t* member = w.member.data();
  for (index_t p = 0; p < count; ++p) member[fill[cell_of[p]]++] = static_cast<std::int32_t>(p);
  const std::int32_t* members = member;
  const index_t* starts = cell_start;

  // Scratch per thread, kept by the mollifier (design §3): the cell's stencil and the tile's
  // buffer (extent[d] cells along d).
  const index_t extent[3] = {buffer_extent_[0], buffer_extent_[1], buffer_extent_[2]};
  const int reach[3] = {reach_[0], reach_[1], reach_[2]};
  const std::int32_t* unfold[3] = {unfold_[0].data(), unfold_[1].data(), unfold_[2].data()};
  const index_t buffer_cells = extent[0] * extent[1] * extent[2];
  const index_t scratch_size = Components * stencil + Components * buffer_cells;
  w.scratch.resize(static_cast<std::size_t>(max_threads() * scratch_size));
  double* scratch_all = w.scratch.data();

  // One cell (i, j, k) holding particles. A particle's weights are the table rows of the 4 or 8
  // nodes around its in-cell offset (mirrored for offsets above 1/2), combined multilinearly and
  // normalised (Eq. 19). Whole-cell table (2-D): a slot is a stencil offset, so the cell's
  // particles are summed on its stencil in slot order (contiguous axpys), and the stencil is
  // added to the tile's buffer. Mirrored table (3-D): each particle's rows go straight onto the
  // buffer, a z line of slots at a time (upwards, or downwards when mirrored along z). The
  // buffer is zeroed on the tile's first occupied cell, so that empty tiles cost nothing.
  auto deposit_radial = [&](std::int32_t i, std::int32_t j, std::int32_t k, index_t first, index_t last,
                            double* stencil_sum, double* buffer, const std::int32_t origin[3]) {
    // buffer cell of stencil position 0 along every direction: (c_d - origin_d)
    double* const cell_corner = buffer + ((index_t(i - origin[0]) * extent[1] + (j - origin[1])) * extent[2] + (k - origin[2]));
    if (!mirrored)
      for (index_t o = 0; o < Components * stencil; ++o) stencil_sum[o] = 0.0;
    for (index_t member_index = first; member_index < last; ++member_index) {
      const index_t p = members[member_index];
      int flip[3];
      index_t m[3];
      double t[3];
      for (int d = 0; d < 3; ++d) {
        double f;
        locate(position[d * stride + p], lo[d], inverse_h[d], n[d], periodic[d], f);
        flip[d] = mirrored && f > 0.5;
        const double v = (flip[d] ? 1.0 - f : f) * node_scale;
        index_t mi = static_cast<index_t>(v);
        mi = mi < last_interval ? mi : last_interval;
        m[d] = folded[d] ? 0 : mi;
        t[d] = folded[d] ? 0.0 : v - static_cast<double>(mi);
      }
      const float* corner_row[8];
      double corner_weight[8];
      int corners = 0;
      double norm = 0.0;
      for (int bit = 0; bit < 8; ++bit) {
        const int bx = bit >> 2, by = (bit >> 1) & 1, bz = bit & 1;
        if ((bx && folded[0]) || (by && folded[1]) || (bz && folded[2])) continue;
        const double w = (bx ? t[0] : 1.0 - t[0]) * (by ? t[1] : 1.0 - t[1]) *
                         (bz ? t[2] : 1.0 - t[2]);
        const index_t key = ((m[0] + bx) * node[1] + (m[1] + by)) * node[2] + (m[2] + bz);
        corner_row[corners] = table + key * slots;
        corner_weight[corners] = w;
        norm += w * table_sum[key];
        ++corners;
      }
      const double inverse_norm = 1.0 / norm;
      double q[Components];
      for (int comp = 0; comp < Components; ++comp)
        q[comp] = quantity[comp * stride + p] * inverse_norm;
      // Combine the corner rows once per slot (one store per slot and component, not one per
      // corner); 4 corners in 2-D, 8 in 3-D (the unused ones weigh 0).
      const float* __restrict__ r[8];
      double w[8];
      for (int c = 0; c < 8; ++c) {
        r[c] = corner_row[c % corners];
        w[c] = c < corners ? corner_weight[c] : 0.0;
      }
      // Whole-cell table: slot s is stencil position s.
      if (!mirrored && corners <= 4) {
        for (index_t s = 0; s < slots; ++s) {
          const double v = w[0] * r[0][s] + w[1] * r[1][s] + w[2] * r[2][s] + w[3] * r[3][s];
          for (int comp = 0; comp < Components; ++comp) stencil_sum[comp * stencil + s] += q[comp] * v;
        }
        continue;
      }
      if (!mirrored) {
        for (index_t s = 0; s < slots; ++s) {
          const double v = w[0] * r[0][s] + w[1] * r[1][s] + w[2] * r[2][s] + w[3] * r[3][s] + w[4] * r[4][s] +
                           w[5] * r[5][s] + w[6] * r[6][s] + w[7] * r[7][s];
          for (int comp = 0; comp < Components; ++comp) stencil_sum[comp * stencil + s] += q[comp] * v;
        }
        continue;
      }
      // Mirrored: slot (sx, sy, sz) of a particle mirrored by flip lands on stencil position
      // (ox[sx], oy[sy], oz[sz]); along z the positions run by +1, or -1 when mirrored along z.
      const std::int32_t* ox = stencil_index[0] + flip[0] * slot[0];
      const std::int32_t* oy = stencil_index[1] + flip[1] * slot[1];
      const std::int32_t* oz = stencil_index[2] + flip[2] * slot[2];
      double line_weights[mollifier_line_slots];
      index_t s = 0;
      for (int sx = 0; sx < slot[0]; ++sx)
        for (int sy = 0; sy < slot[1]; ++sy, s += slot[2]) {
          for (int c = 0; c < slot[2]; ++c)
            line_weights[c] = w[0] * r[0][s + c] + w[1] * r[1][s + c] + w[2] * r[2][s + c] + w[3] * r[3][s + c] +
                              w[4] * r[4][s + c] + w[5] * r[5][s + c] + w[6] * r[6][s + c] + w[7] * r[7][s + c];
          double* line = cell_corner + (index_t(ox[sx]) * extent[1] + oy[sy]) * extent[2] + oz[0];
          for (int comp = 0; comp < Components; ++comp) {
            double* target = line + comp * buffer_cells;
            if (flip[2])
              for (int c = 0; c < slot[2]; ++c) target[-c] += q[comp] * line_weights[c];
            else
              for (int c = 0; c < slot[2]; ++c) target[c] += q[comp] * line_weights[c];
          }
        }
    }
    if (mirrored) return;
    // The stencil onto the tile buffer: stencil position o along d is buffer cell (c_d - origin_d) + o.
    if (span[2] == 1 && extent[2] == 1) {  // one cell along z (2-D): rows contiguous along y
      for (int a = 0; a < span[0]; ++a)
        for (int comp = 0; comp < Components; ++comp) {
          double* __restrict__ line = cell_corner + comp * buffer_cells + a * extent[1];
          const double* __restrict__ from = stencil_sum + comp * stencil + a * span[1];
          for (int b = 0; b < span[1]; ++b) line[b] += from[b];
        }
      return;
    }
    int o = 0;
    for (int a = 0; a < span[0]; ++a)
      for (int b = 0; b < span[1]; ++b) {
        double* line = cell_corner + (index_t(a) * extent[1] + b) * extent[2];
        for (int c = 0; c < span[2]; ++c, ++o)
          for (int comp = 0; comp < Components; ++comp)
            line[comp * buffer_cells + c] += stencil_sum[comp * stencil + o];
      }
  };

  // Tensor kernel: each particle's three lines of weights (exact, coupling/tensor_kernel.hpp),
  // their product times q straight onto the tile's buffer, the contiguous direction innermost
  // (y in 2-D, where z holds a single cell, else z).
  const double radius[3] = {tensor_radius_[0], tensor_radius_[1], tensor_radius_[2]};
  const double delta_per_cell[3] = {delta_per_cell_[0], delta_per_cell_[1], delta_per_cell_[2]};
  // Tensor kernel: the buffer holds a cell's Components values together (cell-major), so that a
  // particle's line along the contiguous direction (y where z holds a single cell, else z) is
  // one run of line * Components doubles: the products q_comp w_c are formed once per particle
  // and each row of the other directions adds its weight times them, in whole vector lanes.
  auto deposit_tensor = [&](auto window_cells, std::int32_t i, std::int32_t j, std::int32_t k, index_t first_member,
                            index_t last_member, double* buffer, const std::int32_t origin[3]) {
    // window > 0: each line spans the 8 cells from -3 (the default kernel on cubic or square
    // cells, reach 3), the same addresses for every particle of a cell; 0: the general case,
    // lines of slot[d] cells from each particle's first.
    constexpr int window = decltype(window_cells)::value;
    const int inner = folded[2] ? 1 : 2;  // the contiguous direction
    // buffer cell of the particle's own cell: (c_d - origin_d) + reach_d along every direction
    const index_t own = (index_t(i - origin[0] + reach[0]) * extent[1] + (j - origin[1] + reach[1])) * extent[2] +
                        (k - origin[2] + reach[2]);
    for (index_t member_index = first_member; member_index < last_member; ++member_index) {
      const index_t p = members[member_index];
      double weight[3][tensor_max_line];
      int first[3];
      double norm = 1.0;
      for (int d = 0; d < 3; ++d) {
        if (folded[d]) {  // every image in the single cell
          weight[d][0] = 1.0;
          first[d] = 0;
          continue;
        }
        double f;
        locate(position[d * stride + p], lo[d], inverse_h[d], n[d], periodic[d], f);
        first[d] = tensor_first_cell(f, radius[d]);
        if constexpr (window > 0)  // the window from -reach
          norm *= tensor_cell_weights<window>(f, -reach[d], delta_per_cell[d], window, weight[d]);
        else
          norm *= tensor_cell_weights(f, first[d], delta_per_cell[d], slot[d], weight[d]);
      }
      const double inverse_norm = 1.0 / norm;  // Eq. 19: the weights sum to one exactly
      double q[Components];
      for (int comp = 0; comp < Components; ++comp) q[comp] = quantity[comp * stride + p] * inverse_norm;
      // the line along the contiguous direction, q_comp w_c, and where it starts
      const int line_cells = window > 0 ? window : slot[inner];
      const int line_start = window > 0 ? -reach[inner] : first[inner];
      const double* w_inner = weight[inner];
      double line[tensor_max_line * Components];
      for (int c = 0; c < line_cells; ++c)
        for (int comp = 0; comp < Components; ++comp) line[c * Components + comp] = q[comp] * w_inner[c];
      const int run = line_cells * Components;
      // rows: the cells the support meets along x (and y in 3-D), from the first of them (6 on the
      // window's path, written as a constant so that the loops unroll)
      const int rows0 = window > 0 ? 6 : slot[0];
      const double* w0 = weight[0] + (window > 0 ? first[0] + reach[0] : 0);
      if (folded[2]) {  // 2-D: rows along x, the line along y
        double* const corner = buffer + (own + index_t(first[0]) * extent[1] + line_start) * Components;
        for (int a = 0; a < rows0; ++a) {
          double* __restrict__ row = corner + index_t(a) * extent[1] * Components;
          const double wa = w0[a];
          for (int r = 0; r < run; ++r) row[r] += wa * line[r];
        }
        continue;
      }
      const int rows1 = window > 0 ? 6 : slot[1];
      const double* w1 = weight[1] + (window > 0 ? first[1] + reach[1] : 0);
      double* const corner = buffer + (own + (index_t(first[0]) * extent[1] + first[1]) * extent[2] + line_start) * Components;
      for (int a = 0; a < rows0; ++a)
        for (int b = 0; b < rows1; ++b) {
          double* __restrict__ row = corner + (index_t(a) * extent[1] + b) * extent[2] * Components;
          const double wab = w0[a] * w1[b];
          for (int r = 0; r < run; ++r) row[r] += wab * line[r];
        }
    }
  };
  // The default kernel on cubic or square cells (delta = dx) meets 6 cells per direction within
  // a reach of 3: its lines then take the fixed window of 8 (unrolled, whole vector lanes).
  bool window_of_8 = !folded[0] && !folded[1];
  for (int d = 0; d < 3; ++d) window_of_8 = window_of_8 && (folded[d] || (slot[d] == 6 && reach[d] == 3));

  // Eight colours (the parity of the tile along each direction); within a colour every tile
  // writes its own cells, so the tiles run concurrently without atomics, in any order.
  const bool parallel = count > parallel_threshold;
  // the buffer's layout: component-major (radial) or a cell's components together (tensor)
  const index_t cell_stride = tensor() ? Components : 1;
  const index_t component_stride = tensor() ? 1 : buffer_cells;
  auto over_tiles = [&](auto&& deposit_cell) {
    for (int colour = 0; colour < 8; ++colour) {
      const int parity[3] = {colour >> 2, (colour >> 1) & 1, colour & 1};
      index_t per[3];
      for (int d = 0; d < 3; ++d) per[d] = (tiles[d] - parity[d] + 1) / 2;
      for_each_uneven(per[0] * per[1] * per[2], parallel, [&](index_t tile, int thread) {
        double* scratch = scratch_all + thread * scratch_size;
        const index_t index[3] = {tile / (per[1] * per[2]), (tile / per[2]) % per[1], tile % per[2]};
        std::int32_t origin[3], end[3];
        for (int d = 0; d < 3; ++d) {
          const index_t t = 2 * index[d] + parity[d];
          origin[d] = tile_edge[d][t];
          end[d] = tile_edge[d][t + 1];
        }
        double* buffer = scratch + Components * stencil;
        bool touched = false;
        for (std::int32_t i = origin[0]; i < end[0]; ++i)
          for (std::int32_t j = origin[1]; j < end[1]; ++j)
            for (std::int32_t k = origin[2]; k < end[2]; ++k) {
              // the cell's particles, the buffer zeroed at the tile's first occupied cell
              const index_t cell = (index_t(i) * n[1] + j) * n[2] + k;
              if (starts[cell] == starts[cell + 1]) continue;
              if (!touched) {
                for (index_t b = 0; b < Components * buffer_cells; ++b) buffer[b] = 0.0;
                touched = true;
              }
              deposit_cell(i, j, k, starts[cell], starts[cell + 1], scratch, buffer, origin);
            }
        if (!touched) return;
        // Flush: buffer cell b along d is the unfolded coordinate origin_d - reach_d + b, folded
        // into the box (periodic image or mirror cell) by unfold[d][origin_d + b].
        index_t span_of[3];
        for (int d = 0; d < 3; ++d) span_of[d] = end[d] - origin[d] + 2 * reach[d];
        for (index_t a = 0; a < span_of[0]; ++a) {
          const index_t ci = unfold[0][origin[0] + a];
          for (index_t b = 0; b < span_of[1]; ++b) {
            const index_t base = (ci * n[1] + unfold[1][origin[1] + b]) * n[2];
            const index_t line = (a * extent[1] + b) * extent[2];
            for (index_t z = 0; z < span_of[2]; ++z) {
              const index_t cell = base + unfold[2][origin[2] + z];
              for (int comp = 0; comp < Components; ++comp)
                out[comp * cells + cell] += buffer[(line + z) * cell_stride + comp * component_stride];
            }
          }
        }
      });
    }
  };
  if (tensor() && window_of_8)
    over_tiles([&](std::int32_t i, std::int32_t j, std::int32_t k, index_t first, index_t last, double*, double* buffer,
                   const std::int32_t origin[3]) {
      deposit_tensor(std::integral_constant<int, 8>{}, i, j, k, first, last, buffer, origin);
    });
  else if (tensor())
    over_tiles([&](std::int32_t i, std::int32_t j, std::int32_t k, index_t first, index_t last, double*, double* buffer,
                   const std::int32_t origin[3]) {
      deposit_tensor(std::integral_constant<int, 0>{}, i, j, k, first, last, buffer, origin);
    });
  else
    over_tiles(deposit_radial);

  const double inverse_volume = 1.0 / cell_volume_;
  for_each(Components * cells, [&](index_t c) { out[c] *= inverse_volume; });
}

void Mollifier::scatter(index_t count, const double* position, index_t stride,
                        const double* quantity, double* out) const {
  scatter_components<1>(count, position, stride, quantity, out);
}

void Mollifier::scatter3(index_t count, const double* position, index_t stride,
                         const double* quantity, double* out) const {
  scatter_components<3>(count, position, stride, quantity, out);
}

void Mollifier::scatter4(index_t count, const double* position, index_t stride,
                         const double* quantity, double* out) const {
  scatter_components<4>(count, position, stride, quantity, out);
}

void Mollifier::scatter5(index_t count, const double* position, index_t stride,
                         const double* quantity, double* out) const {
  scatter_components<5>(count, position, stride, quantity, out);
}

void Mollifier::scatter6(index_t count, const double* position, index_t stride,
                         const double* quantity, double* out) const {
  scatter_components<6>(count, position, stride, quantity, out);
}

void Mollifier::weights(const double point[3], bool direct, const MollifierSettings* quadrature,
                        std::vector<std::int64_t>& cell, std::vector<double>& gamma) const {
  if (tensor()) {
    tensor_weights(point, cell, gamma);
    return;
  }
  std::int32_t c[3];
  int flip[3];
  double g[3];
  for (int d = 0; d < 3; ++d) {
    double f;
    c[d] = locate(point[d], grid_.box.lo[d], 1.0 / grid_.spacing(d),
                  static_cast<std::int32_t>(grid_.cells[d]), grid_.box.periodic[d], f);
    flip[d] = mirrored_ && f > 0.5;
    g[d] = flip[d] ? 1.0 - f : f;
  }
  std::vector<double> row(static_cast<std::size_t>(slot_total_), 0.0);
  if (direct) {
    cell_integrals(g, quadrature ? *quadrature : settings_, row.data());
  } else {
    index_t m[3];
    double t[3];
    for (int d = 0; d < 3; ++d) {
      const double u = g[d] * 2.0 * intervals_;
      const index_t last = (mirrored_ ? intervals_ : 2 * intervals_) - 1;
      m[d] = folded_[d] ? 0 : std::min<index_t>(static_cast<index_t>(u), last);
      t[d] = folded_[d] ? 0.0 : u - static_cast<double>(m[d]);
    }
    for (int bit = 0; bit < 8; ++bit) {
      const int b[3] = {bit >> 2, (bit >> 1) & 1, bit & 1};
      double w = 1.0;
      bool skip = false;
      for (int d = 0; d < 3; ++d) {
        skip = skip || (b[d] && folded_[d]);
        w *= b[d] ? t[d] : 1.0 - t[d];
      }
      if (skip) continue;
      const index_t k = ((m[0] + b[0]) * nodes_[1] + (m[1] + b[1])) * nodes_[2] + (m[2] + b[2]);
      for (index_t s = 0; s < slot_total_; ++s)
        row[static_cast<std::size_t>(s)] +=
            w * static_cast<double>(table_[static_cast<std::size_t>(k * slot_total_ + s)]);
    }
  }
  double norm = 0.0;
  for (double v : row) norm += v;
  std::map<std::int64_t, double> merged;
  index_t s = 0;
  for (int sx = 0; sx < slots_[0]; ++sx)
    for (int sy = 0; sy < slots_[1]; ++sy)
      for (int sz = 0; sz < slots_[2]; ++sz, ++s) {
        const std::int64_t i = target_[0][(flip[0] * grid_.cells[0] + c[0]) * slots_[0] + sx];
        const std::int64_t j = target_[1][(flip[1] * grid_.cells[1] + c[1]) * slots_[1] + sy];
        const std::int64_t k = target_[2][(flip[2] * grid_.cells[2] + c[2]) * slots_[2] + sz];
        merged[grid_.linear(i, j, k)] += row[static_cast<std::size_t>(s)] / norm;
      }
  nonzero_weights(merged, cell, gamma);
}

// The tensor kernel's weights are exact: `direct` and the quadrature do not apply.
void Mollifier::tensor_weights(const double point[3], std::vector<std::int64_t>& cell,
                               std::vector<double>& gamma) const {
  std::int32_t c[3];
  int first[3];
  double weight[3][tensor_max_line];
  double norm = 1.0;
  for (int d = 0; d < 3; ++d) {
    double f;
    c[d] = locate(point[d], grid_.box.lo[d], 1.0 / grid_.spacing(d), static_cast<std::int32_t>(grid_.cells[d]),
                  grid_.box.periodic[d], f);
    first[d] = 0;
    weight[d][0] = 1.0;
    if (folded_[d]) continue;
    first[d] = tensor_first_cell(f, tensor_radius_[d]);
    norm *= tensor_cell_weights(f, first[d], delta_per_cell_[d], slots_[d], weight[d]);
  }
  std::map<std::int64_t, double> merged;
  for (int a = 0; a < slots_[0]; ++a)
    for (int b = 0; b < slots_[1]; ++b)
      for (int e = 0; e < slots_[2]; ++e) {
        std::int64_t ijk[3];
        const int slot[3] = {a, b, e};
        for (int d = 0; d < 3; ++d)
          ijk[d] = fold_into_box(std::int64_t(c[d]) + first[d] + slot[d], grid_.cells[d], grid_.box.periodic[d]);
        merged[grid_.linear(ijk[0], ijk[1], ijk[2])] += weight[0][a] * weight[1][b] * weight[2][e] / norm;
      }
  nonzero_weights(merged, cell, gamma);
}

}  // namespace fluidbed
