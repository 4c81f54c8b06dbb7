// Half Verlet neighbour list in CSR form, for forces summed with Newton's third law in a
// fixed order (contact_sweep.hpp).
//
// Row i holds the partners j > i closer than r_i + r_j + reach, in ascending order, each with
// the periodic image through which it is reached (image_code). Positions are wrapped into the
// box only when lists are built, so an image stays valid for the list's lifetime and the force
// kernel needs no minimum-image arithmetic.
//
// The rows are split into `blocks` contiguous ranges, one per thread. An entry whose partner
// lies in a later block is a cross entry: its pair force is evaluated first, then every block
// sweeps its rows in ascending order. Each particle's force is then summed in ascending partner
// order whatever the number of blocks, which makes results independent of the thread count and
// of when the list was built (restarts are bit-for-bit).
#pragma once
#include <cstdint>
#include <vector>

#include "particles/cell_bins.hpp"
#include "particles/periodic_box.hpp"

namespace fluidbed {

struct NeighborList {
  std::vector<std::int32_t> row_start;  // count + 1
  std::vector<std::int32_t> partner;
  std::vector<std::uint8_t> image;      // image_code of each partner
  int blocks = 1;
  std::vector<std::int32_t> block_start;     // blocks + 1 row boundaries
  std::vector<std::int32_t> cross_start;     // blocks + 1: cross entries of each block's rows
  std::vector<std::int32_t> cross_entry;     // entry index m of each cross entry (ascending)
  std::vector<std::int32_t> cross_row;       // its row i
  std::vector<std::int32_t> incoming_start;  // blocks + 1: cross entries whose partner is in the block
  std::vector<std::int32_t> incoming;        // cross-entry indices, ascending

  // Pairs closer than r_a + r_b + reach (reach = force range + skin), rows split into
  // `threads` blocks (one when the system is small).
  void build(const double* position, const double* radius, index_t stride, index_t count,
             const CellBins& bins, const BoxView& box, double reach, int threads);
  std::size_t pair_entries() const { return partner.size(); }
  std::size_t cross_entries() const { return cross_entry.size(); }
  std::size_t memory_bytes() const;

 private:
  void find_cross_entries();
  std::vector<std::vector<std::int32_t>> found_partner_;  // per-thread search buffers, kept
  std::vector<std::vector<std::uint8_t>> found_image_;
};

}  // namespace fluidbed
