// The separable mollification kernel: Eq. 17's spline along each direction,
//   zeta_t(x - x_p) = zeta(|x - x_p| / delta_t) zeta(|y - y_p| / delta_t) zeta(|z - z_p| / delta_t),
// in place of the paper's radial zeta(|x - x_p| / delta). Eq. 17 is the centred quartic B-spline,
// which integrates to 1 along a line, so each cell integral of Eq. 19 is a product of three
// differences of its closed-form cumulative: exact, with no quadrature and no table.
//
// Width: delta_t = delta sqrt(23/25) gives the product kernel the second moment of the radial
// one along every direction (23/60 delta^2 per direction for the radial kernel in 3-D, and for
// its projection on a 2-D plane; 5/12 delta_t^2 for the 1-D spline), so both filter a smooth
// field alike to leading order, f + (sigma^2 / 2) lap f. Its support is 2.4 delta per direction.
#pragma once
#include <cmath>
#include <cstdint>

#include "core/parallel.hpp"

namespace fluidbed {

// delta_t / delta: equal second moments (see above).
inline const double tensor_width_ratio = std::sqrt(23.0 / 25.0);
inline constexpr double tensor_support = 2.5;  // in units of delta_t
inline constexpr int tensor_max_line = 64;     // cells along one direction one particle may reach

// (x)_+ as (x + |x|) / 2, exact, and arithmetic rather than a comparison, so that it vectorises.
FLUIDBED_INLINE double positive_part(double x) { return 0.5 * (x + std::fabs(x)); }

// Z(s) = int_{-inf}^{s} zeta(|t|) dt: the truncated-power form of the B-spline's integral,
// (1/5!) sum_j (-1)^j C(5, j) (s + 5/2 - j)_+^5, evaluated on the lower half (t = -|s|, where its
// three terms are at most 0.8 and hardly cancel) and reflected, Z(s) = 1 - Z(-s); written
// without branches, so that a loop over a particle's cell edges vectorises.
FLUIDBED_INLINE double spline_cumulative(double s) {
  const double t = -std::fabs(s);
  const double a = positive_part(t + 2.5), b = positive_part(t + 1.5), c = positive_part(t + 0.5);
  const double a2 = a * a, b2 = b * b, c2 = c * c;
  const double lower = (a2 * a2 * a - 5.0 * (b2 * b2 * b) + 10.0 * (c2 * c2 * c)) * (1.0 / 120.0);
  return 0.5 + std::copysign(0.5 - lower, s);  // lower for s < 0, 1 - lower above
}

// The cells one particle reaches along a direction: `count` consecutive cells from offset
// `first` (relative to its own cell), for a kernel radius of `radius` cells (support over the
// spacing) and an in-cell offset in [0, 1].
struct TensorLine {
  int count = 1;   // ceil(2 radius) + 1: every cell the open support can meet
  int lowest = 0;  // the smallest first offset, floor(-radius)
  int highest = 0; // the largest last offset, floor(1 - radius) + count - 1
  explicit TensorLine(double radius) {
    count = static_cast<int>(std::ceil(2.0 * radius)) + 1;
    lowest = static_cast<int>(std::floor(-radius));
    highest = static_cast<int>(std::floor(1.0 - radius)) + count - 1;
  }
};

// The first cell a particle's support meets along a direction (offset from its own cell), for an
// in-cell offset f in [0, 1] and a kernel of radius `radius` cells.
FLUIDBED_INLINE int tensor_first_cell(double f, double radius) { return static_cast<int>(std::floor(f - radius)); }

// Weights along one direction of a particle at in-cell offset f (cell units), with
// delta_per_cell = spacing / delta_t: weight[k] is the share of the cell at offset start + k, for
// k < cells (Cells when known at compile time); returns their sum (1 to round-off when the cells
// cover the support). The edges lie at start + k - f cells from the particle, and the cumulative
// is evaluated at all of them in one loop padded to whole vector lanes (3x faster than 7 edges).
// Cells beyond the support weigh exactly 0: Z is exactly 0 below -2.5 and 1 above 2.5.
template <int Cells = 0>
FLUIDBED_INLINE double tensor_cell_weights(double f, int start, double delta_per_cell, int cells, double* weight) {
  const int count = Cells > 0 ? Cells : cells;
  const double lowest_edge = (start - f) * delta_per_cell;
  const int edges = (count + 4) & ~3;  // count + 1 edges, whole lanes
  double cumulative[tensor_max_line + 4];
  for (int k = 0; k < edges; ++k) cumulative[k] = spline_cumulative(lowest_edge + k * delta_per_cell);
  double sum = 0.0;
  for (int k = 0; k < count; ++k) {
    weight[k] = cumulative[k + 1] - cumulative[k];
    sum += weight[k];
  }
  return sum;
}

}  // namespace fluidbed
