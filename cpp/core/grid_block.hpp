// One rank's block of the grid as the field solvers see it (design §6: the decomposition layer):
// its ghosted Layout, where it sits in the whole grid, what lies across each of its sides, and
// the few operations that cross a seam: the ghost fill and its adjoint (fold), reductions over
// all blocks, and whole grid lines along a cut direction for the line solves. This base class
// is the one-rank case (one block, every side a wall or its own periodic image): the gas solver
// runs the same code on it as on a block of many (RankBlock, core/rank_block.hpp).
#pragma once
#include <array>
#include <vector>

#include "core/decomposition.hpp"
#include "core/field.hpp"
#include "core/halo.hpp"

namespace fluidbed {

// This rank's share of whole grid lines along one direction, line-major: line l's values are
// values[l * length, (l + 1) * length), the blocks' segments in block order.
struct LineShare {
  index_t lines = 0, length = 0;
  std::vector<double> values;
  std::vector<double> scratch;  // the exchange's staging buffer, kept between calls
};

class GridBlock {
 public:
  // The whole grid as one block.
  explicit GridBlock(const std::array<index_t, 3>& cells, const std::array<bool, 3>& periodic);
  GridBlock(const Decomposition& decomposition, int rank);
  virtual ~GridBlock() = default;

  const Decomposition& decomposition() const { return decomposition_; }
  int rank() const { return rank_; }
  const Layout& layout() const { return layout_; }
  // Global index of the block's cell (0, 0, 0).
  const std::array<index_t, 3>& first_cell() const { return first_cell_; }
  const std::array<index_t, 3>& global_cells() const { return decomposition_.cells; }
  index_t global_interior_count() const;
  SideKind side(int d, bool high) const { return decomposition_.side(rank_, d, high); }
  bool wall(int d, bool high) const { return side(d, high) == SideKind::wall; }
  // Lines along d cross ranks.
  bool cut(int d) const { return decomposition_.blocks[d] > 1; }
  bool several() const { return decomposition_.rank_count() > 1; }

  // Ghost fill, direction by direction over the full extent of the others (as fill_halo): the
  // rule on the sides that are a wall or the block's own periodic image, the neighbour's edge
  // layer on the sides facing a rank. Collective when several().
  void fill(double* field, const HaloRules& rules, bool parallel = true) const;
  // The adjoint of fill with the same rules, directions in reverse: ghost values go back to the
  // cell they were copied from, on this block or the neighbour's, and are cleared.
  void fold(double* field, const HaloRules& rules, bool parallel = true) const;

  // The adjoint of filling margin-wide ghost layers, for deposits that reach past a seam: field
  // is a cell field over the block widened by margin_lo / margin_hi cells on the sides facing a
  // rank (extent cells in all, k fastest); the margins' values are added into the neighbours'
  // edge cells, directions in reverse order over the widened extent of the others (so edges and
  // corners arrive in two or three hops), and cleared. Collective when several(); nothing to do
  // on one block, which has no such side.
  virtual void fold_margins(double* field, const std::array<index_t, 3>& extent,
                            const std::array<index_t, 3>& margin_lo, const std::array<index_t, 3>& margin_hi) const {
    (void)field, (void)extent, (void)margin_lo, (void)margin_hi;
  }

  // Reductions over all blocks (collective when several()).
  virtual double sum_all(double local) const { return local; }
  virtual double max_all(double local) const { return local; }

  // Whole lines along a cut direction d through the index box [begin, begin + count) of this
  // block, whose extent along d is the block's segment of each line: gather hands this rank
  // its share of the lines (all blocks' segments joined), scatter writes them back. Collective
  // over the blocks along d; only for cut(d).
  virtual void gather_lines(const double* field, int d, const std::array<index_t, 3>& begin,
                            const std::array<index_t, 3>& count, LineShare& share) const;
  virtual void scatter_lines(double* field, int d, const std::array<index_t, 3>& begin,
                             const std::array<index_t, 3>& count, LineShare& share) const;

 protected:
  // The neighbour exchange of one direction, on the sides facing a rank (none here).
  virtual void exchange_direction(double*, int) const {}
  virtual void fold_direction(double*, int) const {}

 private:
  HaloRules local_rules(const HaloRules& rules) const;  // `keep` on the sides facing a rank

  Decomposition decomposition_;
  int rank_ = 0;
  Layout layout_;
  std::array<index_t, 3> first_cell_{0, 0, 0};
};

}  // namespace fluidbed
