// Uniform bins for the neighbour search: each bin at least as wide as the neighbour-list radius
// along x and y and half of it along z, so every partner of a particle lies in the 3 x 3 x 5
// bins around it (fewer where a periodic direction has few bins, or at a wall).
//
// The bins are those of the whole box; a rank of a decomposition holds a window of them along
// the directions cut between ranks (its block and the ghost layer around it, BinWindow), and
// the stencil does not wrap there: ghost particles stand in for the periodic images.
//
// Storage order (canonical_order): bins in ascending index of the whole box's bins, particles
// of one bin by ascending id. Every rank orders the particles it holds the same way, so each
// particle's force is summed in the same order whatever the decomposition (contact_sweep.hpp).
// A window's coordinates follow the whole box's order (to_canonical), so canonical order is
// also the window's own bin order and the half-stencil search applies on every rank.
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/box.hpp"
#include "particles/particle_store.hpp"

namespace fluidbed {

// The bins a rank holds along one direction: `extent` bins from global bin coordinate `lo`
// (which may lie outside the box, beyond a periodic side); extent 0: the whole direction.
struct BinWindow {
  std::int32_t lo = 0;
  std::int32_t extent = 0;
};

struct CellBins {
  Box box;  // the whole box
  // Bins along z (the fastest index) are half the neighbour radius and the stencil reaches two
  // of them each way: a run of five half bins spans 2.5 radii instead of 3, so the search tests
  // a sixth fewer candidates, at no more loop overhead (the run is contiguous in `members`).
  static constexpr int stencil_reach[3] = {1, 1, 2};
  static constexpr int stencil_row = 6;  // up to 5 distinct bins, then their count
  std::array<std::int32_t, 3> bins{1, 1, 1};         // bins held (the window) along each direction
  std::array<std::int32_t, 3> global_bins{1, 1, 1};  // bins across the whole box
  std::array<BinWindow, 3> window{};
  std::array<double, 3> inverse_bin_size{0, 0, 0};
  std::vector<std::int32_t> bin_start;  // nbins + 1 offsets into `members`
  std::vector<std::int32_t> members;    // particle indices, grouped by bin
  std::vector<std::int32_t> bin_of;     // bin of each particle

  // The whole box's bin grid, then (optionally) the windows a rank holds.
  static std::array<std::int32_t, 3> bins_for(const Box& b, double minimum_bin_size);
  void setup(const Box& b, double minimum_bin_size, const std::array<BinWindow, 3>& windows = {});
  std::int64_t bin_count() const { return std::int64_t(bins[0]) * bins[1] * bins[2]; }
  std::int64_t global_bin_count() const { return std::int64_t(global_bins[0]) * global_bins[1] * global_bins[2]; }
  // The whole box's bin coordinate of a centre (folded into the box along periodic directions).
  std::int32_t global_coordinate(int d, double x) const {
    auto c = static_cast<std::int32_t>(std::floor((x - box.lo[d]) * inverse_bin_size[d]));
    const std::int32_t n = global_bins[d];
    if (box.periodic[d]) {
      // Centres stray at most half a skin beyond a side: one correction, no integer division.
      if (c < 0) c += n;
      if (c >= n) c -= n;
      if (c < 0 || c >= n) c = ((c % n) + n) % n;
      return c;
    }
    return std::clamp<std::int32_t>(c, 0, n - 1);
  }
  // The coordinate within the window (the whole-box one without a window).
  std::int32_t bin_coordinate(int d, double x) const {
    std::int32_t c = global_coordinate(d, x);
    if (window[d].extent == 0) return c;
    c -= window[d].lo;
    if (box.periodic[d]) {
      if (c < 0) c += global_bins[d];
      if (c >= global_bins[d]) c -= global_bins[d];
    }
    return to_canonical(d, std::clamp<std::int32_t>(c, 0, bins[d] - 1));
  }
  // A window across a periodic seam numbers its bins from global bin 0 on (then wraps to the
  // bins before the seam), so that the window's bin order is the whole box's: spatial offset t
  // from the window's low end becomes coordinate (t - canonical_start) mod extent.
  std::int32_t to_canonical(int d, std::int32_t t) const {
    t -= canonical_start[d];
    return t < 0 ? t + bins[d] : t;
  }
  std::int32_t to_spatial(int d, std::int32_t c) const {
    c += canonical_start[d];
    return c >= bins[d] ? c - bins[d] : c;
  }
  // Whether the stencil wraps around direction d (periodic and held whole).
  bool wraps(int d) const { return box.periodic[d] && window[d].extent == 0; }
  // The particles in storage order (see the top of this file), from the bins of the last
  // assign(): order[r] is the row that goes to row r.
  void canonical_order(const std::int64_t* id, std::vector<std::int32_t>& order) const;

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
  // Spatial offset, from the window's low end, of global bin 0 where the window crosses the
  // periodic seam (its coordinates start there: to_canonical), else 0.
  std::array<std::int32_t, 3> canonical_start{0, 0, 0};
  std::size_t memory_bytes() const;
};

}  // namespace fluidbed
