// Uniform Cartesian grid of cells over a Box (the gas grid of the paper). Cell (i, j, k) spans
// [lo + i dx, lo + (i+1) dx) along x, and likewise along y and z.
#pragma once
#include <array>
#include <cstdint>

#include "core/box.hpp"

namespace fluidbed {

struct Grid {
  Box box;
  std::array<std::int64_t, 3> cells{1, 1, 1};

  double spacing(int d) const { return box.length[d] / static_cast<double>(cells[d]); }
  std::int64_t cell_count() const { return cells[0] * cells[1] * cells[2]; }
  // Linear index with k fastest, the order of for_each_cell.
  std::int64_t linear(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return (i * cells[1] + j) * cells[2] + k;
  }
};

}  // namespace fluidbed
