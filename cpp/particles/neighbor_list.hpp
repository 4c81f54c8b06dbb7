// Half Verlet neighbour list in CSR form, for forces summed with Newton's third law in a
// fixed order (contact_sweep.hpp).
//
// Row i holds the partners j > i closer than r_i + r_j + reach, in ascending order, each with
// the periodic image through which it is reached (image_code). Positions are wrapped into the
// box only when lists are built, so an image stays valid for the list's lifetime and the force
// kernel needs no minimum-image arithmetic.
//
// The rows are split into `blocks` contiguous ranges, which the threads take in turn. An entry
// whose partner lies in a later block is a cross entry: its pair force is evaluated first, then
// every block sweeps its rows in ascending order. Each particle's force is then summed in ascending partner
// order whatever the number of blocks, which makes results independent of the thread count and
// of when the list was built (restarts are bit-for-bit).
#pragma once
#include <cstdint>
#include <vector>

#include "particles/cell_bins.hpp"
#include "particles/periodic_box.hpp"

namespace fluidbed {

struct NeighborList {
  // Blocks per thread: threads take blocks in turn, so a bed denser at the bottom (where the
  // first rows are, in bin order) still gives each thread a share of the dense rows.
  static constexpr int blocks_per_thread = 4;
  std::vector<std::int32_t> row_start;  // count + 1: row i is entries row_start[i] to row_start[i + 1] - 1
  int blocks = 1;
  int threads = 1;
  std::vector<std::int32_t> block_start;  // blocks + 1 row boundaries
  // The entries of block b's rows, where the thread that found them wrote them (no copy into
  // one array): entry m of such a row is block_partner[b][m - block_entry_start(b)].
  std::vector<std::vector<std::int32_t>> block_partner;
  std::vector<std::vector<std::uint8_t>> block_image;  // image_code of each partner
  std::vector<std::int32_t> cross_start;     // blocks + 1: cross entries of each block's rows
  std::vector<std::int32_t> cross_entry;     // entry index m of each cross entry (ascending)
  std::vector<std::int32_t> cross_row;       // its row i
  std::vector<std::int32_t> cross_partner;   // its partner j
  std::vector<std::int32_t> incoming_start;  // blocks + 1: cross entries whose partner is in the block
  std::vector<std::int32_t> incoming;        // cross-entry indices, ascending

  // Pairs closer than r_a + r_b + reach (reach = force range + skin), rows split into
  // blocks_per_thread blocks per thread (one block when the system is small).
  // With ghost (several ranks), pairs of two ghost rows are left out.
  void build(const double* position, const double* radius, index_t stride, index_t count,
             const CellBins& bins, const BoxView& box, double reach, int threads,
             const std::uint8_t* ghost = nullptr);
  std::int32_t block_entry_start(int b) const { return row_start[static_cast<std::size_t>(block_start[static_cast<std::size_t>(b)])]; }
  std::size_t pair_entries() const { return row_start.empty() ? 0 : static_cast<std::size_t>(row_start.back()); }
  std::size_t cross_entries() const { return cross_entry.size(); }
  // All entries in row order, as one partner and one image array (for inspection).
  void gather_entries(std::vector<std::int32_t>& partner, std::vector<std::uint8_t>& image) const;
  std::size_t memory_bytes() const;

 private:
  void find_cross_entries();
};

}  // namespace fluidbed
