#include "core/decomposition.hpp"

#include <limits>
#include <stdexcept>
#include <string>

namespace fluidbed {

index_t Decomposition::seam_faces() const {
  index_t faces = 0;
  for (int d = 0; d < 3; ++d) {
    // cuts across d: blocks - 1 inside the box, plus the periodic seam once it joins two blocks
    const index_t cuts = blocks[d] - 1 + (periodic[d] && blocks[d] > 1 ? 1 : 0);
    faces += cuts * (cells[0] * cells[1] * cells[2] / cells[d]);
  }
  return faces;
}

Decomposition choose_decomposition(const std::array<index_t, 3>& cells, const std::array<bool, 3>& periodic,
                                   int ranks, index_t min_cells) {
  if (ranks < 1) throw std::invalid_argument("the rank count must be at least 1");
  Decomposition best;
  index_t best_faces = std::numeric_limits<index_t>::max();
  bool found = false;
  auto fits = [&](int d, int p) { return p == 1 || (cells[d] > 1 && cells[d] / p >= min_cells); };
  for (int px = 1; px <= ranks; ++px) {
    if (ranks % px != 0 || !fits(0, px)) continue;
    for (int py = 1; py <= ranks / px; ++py) {
      if ((ranks / px) % py != 0 || !fits(1, py)) continue;
      const int pz = ranks / px / py;
      if (!fits(2, pz)) continue;
      Decomposition d{cells, {px, py, pz}, periodic};
      const index_t faces = d.seam_faces();
      // px ascending: a tie keeps the fewer cuts along x; within one px it goes to more cuts
      // along y than z, since z is the contiguous direction of storage (cells, and particles
      // in bin order): a cut across z scatters the halo and ghost rows
      const bool tie_to_y = faces == best_faces && px == best.blocks[0] && py > best.blocks[1];
      if (faces < best_faces || tie_to_y) {
        best = d;
        best_faces = faces;
        found = true;
      }
    }
  }
  if (!found)
    throw std::invalid_argument("no split of the grid " + std::to_string(cells[0]) + " x " + std::to_string(cells[1]) +
                                " x " + std::to_string(cells[2]) + " into " + std::to_string(ranks) +
                                " blocks of at least " + std::to_string(min_cells) + " cells per direction");
  return best;
}

}  // namespace fluidbed
