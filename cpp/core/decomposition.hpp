// The domain decomposition's geometry: the grid's cells cut into px x py x pz blocks, one per
// rank, and what lies across each side of a block (a wall, the block's own periodic image, or
// a neighbour rank). One rank is the degenerate case of the same description: every side is
// a wall or the block's own periodic image. No MPI here: this is what every rank computes
// alike, so that all agree on who owns which cells and who borders whom.
#pragma once
#include <array>
#include <cstdint>

#include "core/parallel.hpp"

namespace fluidbed {

enum class SideKind : std::uint8_t {
  wall,      // the box's boundary (inflow, outflow, wall)
  periodic,  // the box's periodic seam, closed by the block itself (one block along it)
  neighbor,  // another block (possibly through the periodic seam)
};

struct Decomposition {
  std::array<index_t, 3> cells{1, 1, 1};    // the whole grid
  std::array<int, 3> blocks{1, 1, 1};       // blocks per direction (px, py, pz)
  std::array<bool, 3> periodic{false, true, true};

  int rank_count() const { return blocks[0] * blocks[1] * blocks[2]; }
  // Block coordinates of a rank, z fastest (the order of the grid's cells).
  std::array<int, 3> coordinates(int rank) const {
    return {rank / (blocks[1] * blocks[2]), (rank / blocks[2]) % blocks[1], rank % blocks[2]};
  }
  int rank_at(const std::array<int, 3>& c) const { return (c[0] * blocks[1] + c[1]) * blocks[2] + c[2]; }

  // The cells [first, end) of block b along d: as even as the count allows, larger blocks first
  // never differing by more than one cell.
  index_t first_cell(int d, int b) const { return cells[d] * b / blocks[d]; }
  index_t end_cell(int d, int b) const { return cells[d] * (b + 1) / blocks[d]; }

  // What lies across side `high` (false: the low side) of `rank`'s block along d.
  SideKind side(int rank, int d, bool high) const {
    const int b = coordinates(rank)[d];
    const bool at_box_side = high ? b == blocks[d] - 1 : b == 0;
    if (!at_box_side) return SideKind::neighbor;
    if (!periodic[d]) return SideKind::wall;
    return blocks[d] == 1 ? SideKind::periodic : SideKind::neighbor;
  }
  // The rank across that side; the rank itself for its own periodic image, -1 for a wall.
  int neighbor(int rank, int d, bool high) const {
    if (side(rank, d, high) == SideKind::wall) return -1;
    auto c = coordinates(rank);
    c[d] = (c[d] + (high ? 1 : blocks[d] - 1)) % blocks[d];
    return rank_at(c);
  }
  // The rank owning the block that holds cell index `cell` along every direction.
  int owner_of_cell(const std::array<index_t, 3>& cell) const {
    std::array<int, 3> c{};
    for (int d = 0; d < 3; ++d) c[d] = block_of(d, cell[d]);
    return rank_at(c);
  }
  int block_of(int d, index_t cell) const {
    // the inverse of first_cell: the largest b with cells * b / blocks <= cell
    int b = static_cast<int>(((cell + 1) * blocks[d] - 1) / cells[d]);
    while (b > 0 && first_cell(d, b) > cell) --b;
    while (b + 1 < blocks[d] && first_cell(d, b + 1) <= cell) ++b;
    return b;
  }

  // Faces between blocks (one per cell face on a rank seam, periodic seams between blocks
  // included): what a halo exchange moves per ghost layer and field.
  index_t seam_faces() const;
};

// The decomposition of `ranks` blocks with the fewest seam faces, every block at least
// `min_cells` wide along each direction it cuts; a direction of one cell is never cut. Ties go
// to fewer cuts along x (the vertical), where the bed is densest, then to cuts along y rather
// than z (z is the contiguous direction of storage). Throws std::invalid_argument when no split
// fits.
Decomposition choose_decomposition(const std::array<index_t, 3>& cells, const std::array<bool, 3>& periodic,
                                   int ranks, index_t min_cells = 2);

}  // namespace fluidbed
