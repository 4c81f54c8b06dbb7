#include "coupling/block_mollifier.hpp"

#include <stdexcept>
#include <string>

namespace fluidbed {

BlockMollifier::BlockMollifier(const Mollifier& whole, const GridBlock& block) : whole_(whole), block_(block) {
  const Grid& grid = whole.grid();
  if (grid.cells != block.global_cells())
    throw std::invalid_argument("BlockMollifier: the mollifier's grid and the block's differ");
  bool any = false;
  Grid widened = grid;
  for (int d = 0; d < 3; ++d) {
    const index_t n = block.layout().n[d];
    widened_[d] = n;
    if (!block.cut(d)) continue;
    const index_t margin = Mollifier::reach_bound(whole.kernel_width(), grid.spacing(d));
    // the narrowest block of the split, alike on every rank, so that all refuse together
    const index_t narrowest = grid.cells[d] / block.decomposition().blocks[d];
    if (narrowest < margin)
      throw std::invalid_argument("the mollifier's kernel reaches " + std::to_string(margin) + " cells along " +
                                  std::string(1, "xyz"[d]) + ", more than the narrowest block of " +
                                  std::to_string(narrowest) + " cells (" + std::to_string(grid.cells[d]) +
                                  " cells in " + std::to_string(block.decomposition().blocks[d]) +
                                  " blocks): use fewer ranks along it");
    margin_lo_[d] = block.side(d, false) == SideKind::neighbor ? margin : 0;
    margin_hi_[d] = block.side(d, true) == SideKind::neighbor ? margin : 0;
    widened_[d] = n + margin_lo_[d] + margin_hi_[d];
    any = true;
  }
  if (!any) return;
  for (int d = 0; d < 3; ++d) {
    const double h = grid.spacing(d);
    widened.cells[d] = widened_[d];
    widened.box.lo[d] = grid.box.lo[d] + static_cast<double>(block.first_cell()[d] - margin_lo_[d]) * h;
    widened.box.length[d] = static_cast<double>(widened_[d]) * h;
    // a cut direction continues into the margins: neither wrap nor mirror there
    widened.box.periodic[d] = grid.box.periodic[d] && !block.cut(d);
  }
  own_ = std::make_unique<Mollifier>(widened, whole.kernel_width(), whole.settings());
  for (int d = 0; d < 3; ++d)
    if (own_->reach(d) > (block.cut(d) ? Mollifier::reach_bound(whole.kernel_width(), grid.spacing(d)) : 1 << 30))
      throw std::logic_error("BlockMollifier: the kernel reaches beyond the margins");
}

void BlockMollifier::scatter(int components, index_t count, const double* position, index_t stride,
                             const double* quantity, const std::uint8_t* ghost, double* out) {
  if (components != 1 && (components < 3 || components > 6))
    throw std::invalid_argument("BlockMollifier: 1, 3, 4, 5 or 6 components");
  const double* q = quantity;
  if (ghost != nullptr) {  // ghost rows carry nothing: their owners deposit them
    masked_.assign(quantity, quantity + static_cast<std::size_t>(components) * stride);
    double* m = masked_.data();
    for_each(count, [=](index_t i) {
      if (ghost[i])
        for (int c = 0; c < components; ++c) m[c * stride + i] = 0.0;
    });
    q = masked_.data();
  }
  const Mollifier& mollifier = this->mollifier();
  const index_t widened_cells = widened_[0] * widened_[1] * widened_[2];
  double* target = out;
  if (own_) {
    widened_out_.resize(static_cast<std::size_t>(components * widened_cells));
    target = widened_out_.data();
  }
  if (components == 1) mollifier.scatter(count, position, stride, q, target);
  if (components == 3) mollifier.scatter3(count, position, stride, q, target);
  if (components == 4) mollifier.scatter4(count, position, stride, q, target);
  if (components == 5) mollifier.scatter5(count, position, stride, q, target);
  if (components == 6) mollifier.scatter6(count, position, stride, q, target);
  if (!own_) return;
  const std::array<index_t, 3> n = block_.layout().n, w = widened_, lo = margin_lo_;
  const index_t cells = n[0] * n[1] * n[2];
  for (int c = 0; c < components; ++c) {
    double* field = target + c * widened_cells;
    block_.fold_margins(field, widened_, margin_lo_, margin_hi_);
    double* o = out + c * cells;
    for_each_cell(n[0], n[1], n[2], [=](index_t i, index_t j, index_t k) {
      o[(i * n[1] + j) * n[2] + k] = field[((i + lo[0]) * w[1] + j + lo[1]) * w[2] + k + lo[2]];
    });
  }
}

}  // namespace fluidbed
