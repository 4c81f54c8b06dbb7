// Uniform bins for the neighbour search: each bin at least as wide as the neighbour-list radius
// along x and y and half of it along z, so every partner of a particle lies in the 3 x 3 x 5
// bins around it (fewer where a periodic direction has few bins, or at a wall).
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/box.hpp"
#include "particles/particle_store.hpp"

namespace fluidbed {

struct CellBins {
  Box box;
  // Bins along z (the fastest index) are half the neighbour radius and the stencil reaches two
  // of them each way: a run of five half bins spans 2.5 radii instead of 3, so the search tests
  // a sixth fewer candidates, at no more loop overhead (the run is contiguous in `members`).
  static constexpr int stencil_reach[3] = {1, 1, 2};
  static constexpr int stencil_row = 6;  // up to 5 distinct bins, then their count
  std::array<std::int32_t, 3> bins{1, 1, 1};
  std::array<double, 3> inverse_bin_size{0, 0, 0};
  std::vector<std::int32_t> bin_start;  // nbins + 1 offsets into `members`
  std::vector<std::int32_t> members;    // particle indices, grouped by bin
  std::vector<std::int32_t> bin_of;     // bin of each particle

  void setup(const Box& b, double minimum_bin_size);
  std::int64_t bin_count() const { return std::int64_t(bins[0]) * bins[1] * bins[2]; }
  std::int32_t bin_coordinate(int d, double x) const {
    auto c = static_cast<std::int32_t>(std::floor((x - box.lo[d]) * inverse_bin_size[d]));
    if (box.periodic[d]) {
      // Centres stray at most half a skin beyond a side: one correction, no integer division.
      if (c < 0) c += bins[d];
      if (c >= bins[d]) c -= bins[d];
      if (c < 0 || c >= bins[d]) c = ((c % bins[d]) + bins[d]) % bins[d];
      return c;
    }
    return std::clamp<std::int32_t>(c, 0, bins[d] - 1);
  }
  std::int32_t linear(std::int32_t i, std::int32_t j, std::int32_t k) const {
    return (i * bins[1] + j) * bins[2] + k;
  }
  // Counting sort of the particles by bin.
  void assign(const double* position, index_t stride, index_t count);
  // After the particles were reordered by `members` (ParticleStore::permute): bin b then holds
  // rows bin_start[b] to bin_start[b + 1] - 1, and the search takes the half stencil
  // (neighbor_list.cpp). members and bin_of still describe the order before, and go unread.
  void mark_sorted() { sorted = true; }
  bool sorted = false;
  // Distinct neighbouring bin coordinates along d around c (up to 2 stencil_reach[d] + 1 of
  // them); returns how many.
  int stencil(int d, std::int32_t c, std::int32_t* out) const;
  // The same, tabulated at setup in ascending order: neighbours_of[d][stencil_row c + q] for q
  // below the count in neighbours_of[d][stencil_row c + stencil_row - 1].
  std::array<std::vector<std::int32_t>, 3> neighbours_of;
  // The stencil's bins along the last (fastest) direction merged into runs of consecutive
  // bins, whose members are contiguous in `members`: z_runs[5 c] runs, then (first, last) pairs.
  std::vector<std::int32_t> z_runs;
  std::size_t memory_bytes() const;
};

}  // namespace fluidbed
