#include "core/grid_block.hpp"

#include <stdexcept>

namespace fluidbed {

GridBlock::GridBlock(const std::array<index_t, 3>& cells, const std::array<bool, 3>& periodic)
    : GridBlock(Decomposition{cells, {1, 1, 1}, periodic}, 0) {}

GridBlock::GridBlock(const Decomposition& decomposition, int rank) : decomposition_(decomposition), rank_(rank) {
  const auto c = decomposition_.coordinates(rank);
  std::array<index_t, 3> cells{};
  for (int d = 0; d < 3; ++d) {
    first_cell_[d] = decomposition_.first_cell(d, c[d]);
    cells[d] = decomposition_.end_cell(d, c[d]) - first_cell_[d];
  }
  layout_ = Layout::of(cells);
}

index_t GridBlock::global_interior_count() const {
  const auto& n = decomposition_.cells;
  return n[0] * n[1] * n[2];
}

HaloRules GridBlock::local_rules(const HaloRules& rules) const {
  HaloRules local = rules;
  for (int d = 0; d < 3; ++d) {
    if (side(d, false) == SideKind::neighbor) local.lo[d] = Halo::keep;
    if (side(d, true) == SideKind::neighbor) local.hi[d] = Halo::keep;
  }
  return local;
}

void GridBlock::fill(double* field, const HaloRules& rules, bool parallel) const {
  const HaloRules local = local_rules(rules);
  for (int d = 0; d < 3; ++d) {
    fill_halo_direction(field, layout_, d, local.lo[d], local.hi[d], parallel);
    if (cut(d)) exchange_direction(field, d);
  }
}

void GridBlock::fold(double* field, const HaloRules& rules, bool parallel) const {
  const HaloRules local = local_rules(rules);
  for (int d = 2; d >= 0; --d) {
    if (cut(d)) fold_direction(field, d);
    fold_halo_direction(field, layout_, d, local.lo[d], local.hi[d], parallel);
  }
}

void GridBlock::gather_lines(const double*, int d, const std::array<index_t, 3>&, const std::array<index_t, 3>&,
                             LineShare&) const {
  throw std::logic_error("GridBlock::gather_lines: direction " + std::to_string(d) + " is not cut");
}

void GridBlock::scatter_lines(double*, int d, const std::array<index_t, 3>&, const std::array<index_t, 3>&,
                              LineShare&) const {
  throw std::logic_error("GridBlock::scatter_lines: direction " + std::to_string(d) + " is not cut");
}

}  // namespace fluidbed
