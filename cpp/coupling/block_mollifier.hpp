// Mollification (Eqs. 17-19) on one rank's block of a decomposed grid. The particles this rank
// owns are spread by a Mollifier over the block widened by `margin` cells on every side that
// faces a rank (walls and a block's own periodic seam are handled inside the Mollifier, as on
// one process); the margins' values are then folded into the neighbours' edge cells
// (GridBlock::fold_margins), so each cell ends with the contributions of every particle whose
// support reaches it. Each particle's weights still sum to one (Eq. 19): conservation holds to
// round-off across rank seams. On one block this is the whole-grid Mollifier itself.
#pragma once
#include <array>
#include <memory>
#include <vector>

#include "core/field.hpp"
#include "core/grid_block.hpp"
#include "coupling/mollifier.hpp"

namespace fluidbed {

class BlockMollifier {
 public:
  // whole: the whole-grid mollifier (its kernel width and quadrature are reused); block: this
  // rank's block of the same grid. Throws std::invalid_argument when a block is narrower than
  // the kernel's reach along a direction it is cut.
  BlockMollifier(const Mollifier& whole, const GridBlock& block);

  // out[c * cells + linear(i, j, k)] over the block's cells (i, j, k from the block's first
  // cell, k fastest): sum_p gamma_pc q_p / V_c for the rows with owned(p) (ghost rows ignored).
  // Collective when the block is one of several.
  void scatter(int components, index_t count, const double* position, index_t stride, const double* quantity,
               const std::uint8_t* ghost, double* out);

  const Mollifier& mollifier() const { return own_ ? *own_ : whole_; }
  const std::array<index_t, 3>& margin_lo() const { return margin_lo_; }
  const std::array<index_t, 3>& margin_hi() const { return margin_hi_; }

 private:
  const Mollifier& whole_;
  const GridBlock& block_;
  std::unique_ptr<Mollifier> own_;  // over the widened block, where the block has a neighbour
  std::array<index_t, 3> margin_lo_{0, 0, 0}, margin_hi_{0, 0, 0}, widened_{1, 1, 1};
  std::vector<double> masked_, widened_out_;
};

}  // namespace fluidbed
