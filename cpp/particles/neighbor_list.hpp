// Full Verlet neighbour list in CSR form: every pair is stored for both particles, so the
// force on a particle is a gather over its own row, written by one thread, without atomics and
// in a fixed order (rows are sorted by partner index, which makes the sums independent of
// when the list was built: restarts are bit-for-bit).
#pragma once
#include <cstdint>
#include <vector>

#include "particles/cell_bins.hpp"
#include "particles/periodic_box.hpp"

namespace fluidbed {

struct NeighborList {
  std::vector<std::int32_t> row_start;  // count + 1
  std::vector<std::int32_t> partner;

  // Pairs closer than r_a + r_b + reach (reach = force range + skin).
  void build(const double* position, const double* radius, index_t stride, index_t count,
             const CellBins& bins, const BoxView& box, double reach);
  std::size_t pair_entries() const { return partner.size(); }
  std::size_t memory_bytes() const {
    return (row_start.capacity() + partner.capacity()) * sizeof(std::int32_t);
  }
};

}  // namespace fluidbed
