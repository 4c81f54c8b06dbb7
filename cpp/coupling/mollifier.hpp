// Particle -> gas mollification (paper §3.2, Eqs. 17-19).
//
// Two kernels (MollifierSettings::kernel). The default, `tensor`, is the product of Eq. 17's
// spline along each direction, widened to the radial kernel's second moment
// (coupling/tensor_kernel.hpp): its cell integrals are exact products of closed forms. `radial`
// is the paper's kernel as written, below.
//
// Radial: a particle quantity q_p is spread over the cells around the particle with the weights
//   gamma_i = int_{V_i} zeta(|x - x_p| / delta) dV / sum_j int_{V_j} zeta(|x - x_p| / delta) dV,
// zeta the radial quartic B-spline of Eq. 17 (support |x| <= 2.5 delta). The denominator is
// evaluated with the same quadrature as the numerator, so sum_i gamma_i = 1 to round-off for
// every particle (Eq. 19): the mollified field conserves q exactly.
//
// Boundaries: along a periodic direction the weight of a cell beyond the box goes to its
// periodic image; along a walled direction it goes to the mirror cell inside the box (cell -1 ->
// 0, -2 -> 1, n -> n-1, ...), so the total stays in the domain. A periodic direction with fewer
// cells than the kernel spans (a 2-D case: one cell along z) folds every image into its cells.
//
// Speed: the weights depend only on where the particle sits inside its cell, so they are
// tabulated at construction on a lattice of in-cell offsets (over the whole cell, or over half of
// it read mirrored where the whole-cell table would be too large) and interpolated
// multilinearly; the per-particle normalisation is applied to the interpolated weights, so
// conservation stays exact and only the distribution among cells carries the (measured,
// documented: docs/coupling.md) interpolation error. The scatter is a deterministic gather per
// cell over tiles of 4 colours: no atomics, the same bits for any thread count.
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "core/grid.hpp"
#include "core/parallel.hpp"

namespace fluidbed {

enum class MollifierKernel { tensor, radial };

struct MollifierSettings {
  MollifierKernel kernel = MollifierKernel::tensor;
  // The rest concerns the radial kernel's table and quadrature.
  // Table resolution: node spacing 1/(2 table_intervals) of a cell along each direction (the
  // number of intervals over half a cell); 0 picks the default (16, or 64 when a direction has a
  // single cell, as in 2-D).
  int table_intervals = 0;
  // Quadrature of the cell integrals of zeta (Eq. 19): each cell range along x and y is split where
  // it crosses the spline knots (|x| = 0.5, 1.5 delta) and clipped to the support, each piece cut
  // into `outer_subintervals` parts with `outer_points` Gauss-Legendre nodes; along z the pieces
  // between knot crossings, where zeta is smooth, take `inner_points` nodes each.
  int outer_points = 4;
  int outer_subintervals = 2;
  int inner_points = 8;
  // Table over the half cell read mirrored (1), over the whole cell (0), or automatic (-1):
  // whole cell unless that table would exceed 16 MiB.
  int mirror = -1;
};

// Largest number of cells one particle may reach (a bound on kernel_width / spacing: beyond it
// the table and the per-thread scratch would grow without bound).
inline constexpr int mollifier_max_slots = 4096;
inline constexpr int mollifier_max_stencil = 4096;
inline constexpr int mollifier_line_slots = 64;  // cells along z one particle may reach (mirrored table)

class Mollifier {
 public:
  // grid.box.periodic says which directions wrap; kernel_width = delta of Eq. 17 [m], 0 for dx.
  Mollifier(const Grid& grid, double kernel_width);
  Mollifier(const Grid& grid, double kernel_width, const MollifierSettings& settings);

  // Per-unit-volume fields on the cells (size grid.cell_count(), linear index grid.linear(i,j,k)):
  // out[c] = sum_p gamma_{p,c} q_p / V_c, so that sum_c out[c] V_c = sum_p q_p.
  // position is component-major (x of particle p at position[p], y at position[stride + p], ...).
  void scatter(index_t count, const double* position, index_t stride, const double* quantity,
               double* out) const;
  // Three components at once: quantity and out are component-major (q[d*stride + p],
  // out[d*cells + c]).
  // Five components in one pass (the coupled step's solid volume, drag coefficient and the
  // three components of the explicit force share the weights); four in 2-D (two force
  // components).
  void scatter4(index_t count, const double* position, index_t stride, const double* quantity,
                double* out) const;
  void scatter5(index_t count, const double* position, index_t stride, const double* quantity,
                double* out) const;
  void scatter3(index_t count, const double* position, index_t stride, const double* quantity,
                double* out) const;
  // Six: the five and the particles' surface moment pi d^2 / 6 of a polydisperse bed (the local
  // Sauter mean diameter is the solid volume over it).
  void scatter6(index_t count, const double* position, index_t stride, const double* quantity,
                double* out) const;

  // Weights of one particle, duplicates (folded cells) merged: linear cell indices and gamma.
  // direct = true evaluates the cell integrals by quadrature at the exact position (with
  // `quadrature`, or the table's settings when null) instead of interpolating the table.
  void weights(const double point[3], bool direct, const MollifierSettings* quadrature,
               std::vector<std::int64_t>& cell, std::vector<double>& gamma) const;

  const Grid& grid() const { return grid_; }
  double kernel_width() const { return kernel_width_; }
  const MollifierSettings& settings() const { return settings_; }
  bool tensor() const { return settings_.kernel == MollifierKernel::tensor; }
  // Cells beyond its own that a particle's weights reach along d (0 where a single cell folds).
  int reach(int d) const { return reach_[d]; }
  // An upper bound of reach(d) for a grid of this spacing, robust to its last bits.
  static int reach_bound(double kernel_width, double spacing);
  int table_intervals() const { return intervals_; }
  bool table_mirrored() const { return mirrored_; }
  std::size_t table_bytes() const { return table_.size() * sizeof(float); }
  index_t slot_count() const { return slot_total_; }
  double cell_volume() const { return cell_volume_; }
  double table_build_seconds() const { return build_seconds_; }

 private:
  // Raw cell integrals (in units of delta^3) of zeta for a particle at in-cell offset g
  // (cell units, in [0, 1/2] for the mirrored table, [0, 1] otherwise), one value per stencil
  // slot, slot order (x, y, z) with z fastest.
  void cell_integrals(const double g[3], const MollifierSettings& quadrature, double* slots) const;
  void tensor_weights(const double point[3], std::vector<std::int64_t>& cell, std::vector<double>& gamma) const;
  void build_radial_table();
  void build_tensor_lines();
  void build_tiles();
  template <int Components>
  void scatter_components(index_t count, const double* position, index_t stride,
                          const double* quantity, double* out) const;

  Grid grid_;
  double kernel_width_;
  MollifierSettings settings_;
  int intervals_ = 16;
  bool mirrored_ = true;  // table over [0, 1/2] read mirrored, or over the whole cell
  double cell_volume_ = 1.0;
  double build_seconds_ = 0.0;

  // Per direction: stencil offsets a (cells relative to the particle's cell) in [offset_min_,
  // offset_max_], those met by the support for an in-cell offset in [0, 1/2] (mirrored table) or
  // [0, 1] (whole-cell table: -reach .. reach); a folded direction (a single cell) has one slot.
  std::array<int, 3> offset_min_{}, offset_max_{};
  std::array<bool, 3> folded_{};
  std::array<int, 3> slots_{};   // slots along each direction
  std::array<int, 3> nodes_{};   // table nodes along each direction (1 where a single cell folds)
  index_t slot_total_ = 0;
  // target_[d][((flip * n_d) + c) * slots_[d] + s]: cell coordinate receiving slot s of a particle in
  // cell c (flip = the particle sits in the upper half and the table is read mirrored).
  std::array<std::vector<std::int32_t>, 3> target_;
  // The scatter sums the particles of one cell into a stencil of span_[d] = 2 reach + 1 offsets
  // (1 where folded), then onto a buffer of its tile, which is folded into the field once:
  // stencil_index_[d][flip * slots_[d] + s] is the stencil position of slot s.
  std::array<int, 3> reach_{}, span_{};
  std::array<std::vector<std::int32_t>, 3> stencil_index_;
  // Tensor kernel: per direction the kernel's radius in cells and the spacing in units of
  // delta_t; a particle's weights run over slots_[d] cells from its offset `first`.
  std::array<double, 3> tensor_radius_{}, delta_per_cell_{};
  std::vector<float> table_;       // [node][slot], raw integrals (single precision)
  std::vector<double> table_sum_;  // [node]: sum over slots (the Eq. 19 denominator)

  // Colouring of the scatter: tiles along each direction (one where it is too short), each
  // at least 2 * reach cells wide, so that tiles of equal parity never write the same cell and
  // run concurrently without atomics; tile t along d spans [tile_edge_[d][t], tile_edge_[d][t+1]).
  std::array<int, 3> tiles_{1, 1, 1};
  std::array<std::vector<std::int32_t>, 3> tile_edge_;
  // A tile's buffer: buffer_extent_[d] cells along d (the widest tile and 2 * reach); buffer
  // cell b of a tile starting at cell o is the box's cell unfold_[d][o + b].
  std::array<index_t, 3> buffer_extent_{1, 1, 1};
  std::array<std::vector<std::int32_t>, 3> unfold_;

  // The scatter's working arrays, kept between calls so that a time step allocates nothing once
  // the particle count has been reached (a scatter is therefore not reentrant on one object).
  struct Workspace {
    std::vector<std::int32_t> cell_of, member;  // per particle: its cell; particles in cell order
    std::vector<index_t> cell_start, fill;      // per cell: its first place in `member`
    std::vector<double> scratch;                // per thread: class rows, stencil, tile buffer
  };
  mutable Workspace workspace_;
};

}  // namespace fluidbed
