#include "particles/cell_bins.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace fluidbed {

std::array<std::int32_t, 3> CellBins::bins_for(const Box& b, double minimum_bin_size) {
  std::array<std::int32_t, 3> n{};
  for (int d = 0; d < 3; ++d) {
    const double size = minimum_bin_size / stencil_reach[d];
    n[d] = std::max<std::int32_t>(1, static_cast<std::int32_t>(std::floor(b.length[d] / size)));
  }
  return n;
}

void CellBins::setup(const Box& b, double minimum_bin_size, const std::array<BinWindow, 3>& windows) {
  box = b;
  global_bins = bins_for(b, minimum_bin_size);
  window = windows;
  for (int d = 0; d < 3; ++d) {
    inverse_bin_size[d] = global_bins[d] / b.length[d];
    bins[d] = window[d].extent > 0 ? window[d].extent : global_bins[d];
    canonical_start[d] = 0;
    if (window[d].extent > 0 && b.periodic[d]) {
      const std::int32_t n = global_bins[d];
      const std::int32_t zero_at = ((n - window[d].lo) % n + n) % n;  // where global bin 0 sits
      canonical_start[d] = zero_at < bins[d] ? zero_at : 0;
    }
  }
  bin_start.assign(static_cast<std::size_t>(bin_count() + 1), 0);
  for (int d = 0; d < 3; ++d) {
    neighbours_of[d].assign(static_cast<std::size_t>(stencil_row * bins[d]), 0);
    for (std::int32_t c = 0; c < bins[d]; ++c) {
      std::int32_t* row = neighbours_of[d].data() + stencil_row * c;
      row[stencil_row - 1] = stencil(d, c, row);
      std::sort(row, row + row[stencil_row - 1]);
    }
  }
  z_runs.assign(static_cast<std::size_t>(5 * bins[2]), 0);
  for (std::int32_t c = 0; c < bins[2]; ++c) {
    const std::int32_t* sorted = neighbours_of[2].data() + stencil_row * c;  // ascending
    const int count = sorted[stencil_row - 1];
    std::int32_t* runs = z_runs.data() + 5 * c;
    for (int q = 0; q < count; ++q) {
      if (runs[0] > 0 && runs[2 * runs[0]] == sorted[q] - 1) {
        runs[2 * runs[0]] = sorted[q];  // extends the current run
      } else {
        ++runs[0];
        runs[2 * runs[0] - 1] = runs[2 * runs[0]] = sorted[q];
      }
    }
  }
}

void CellBins::assign(const double* position, index_t stride, index_t count) {
  const auto n = static_cast<std::size_t>(count);
  bin_of.resize(n);
  members.resize(n);
  const double* x = position;
  const double* y = position + stride;
  const double* z = position + 2 * stride;
  for_each(count, [&](index_t p) {
    bin_of[p] = linear(bin_coordinate(0, x[p]), bin_coordinate(1, y[p]), bin_coordinate(2, z[p]));
  });
  sorted = false;
  std::fill(bin_start.begin(), bin_start.end(), 0);
  for (std::size_t p = 0; p < n; ++p) ++bin_start[static_cast<std::size_t>(bin_of[p]) + 1];
  // bin_start[b + 1] becomes bin b's first row (an exclusive sum), then serves as its fill
  // pointer, which ends at its last row + 1: the offsets, with no second array.
  std::int32_t running = 0;
  for (std::size_t b = 1; b < bin_start.size(); ++b) running += std::exchange(bin_start[b], running);
  for (std::size_t p = 0; p < n; ++p)
    members[static_cast<std::size_t>(bin_start[static_cast<std::size_t>(bin_of[p]) + 1]++)] = static_cast<std::int32_t>(p);
}

int CellBins::stencil(int d, std::int32_t c, std::int32_t* out) const {
  int count = 0;
  const std::int32_t t = to_spatial(d, c);
  for (int offset = -stencil_reach[d]; offset <= stencil_reach[d]; ++offset) {
    std::int32_t b = t + offset;
    if (wraps(d)) {
      b = (b + bins[d]) % bins[d];
    } else if (b < 0 || b >= bins[d]) {
      continue;
    }
    b = to_canonical(d, b);
    bool seen = false;
    for (int q = 0; q < count; ++q) seen = seen || out[q] == b;
    if (!seen) out[count++] = b;
  }
  return count;
}

void CellBins::canonical_order(const std::int64_t* id, std::vector<std::int32_t>& order) const {
  order.resize(members.size());
  std::int32_t* out = order.data();
  const std::int32_t* member = members.data();
  std::size_t filled = 0;
  for (std::int32_t b = 0; b < static_cast<std::int32_t>(bin_count()); ++b) {
    const std::int32_t first = bin_start[static_cast<std::size_t>(b)], end = bin_start[static_cast<std::size_t>(b) + 1];
    // A bin holds a few particles: insertion sort by id.
    const std::size_t bin_begin = filled;
    for (std::int32_t t = first; t < end; ++t, ++filled) {
      const std::int32_t row = member[t];
      std::size_t k = filled;
      for (; k > bin_begin && id[out[k - 1]] > id[row]; --k) out[k] = out[k - 1];
      out[k] = row;
    }
  }
}

std::size_t CellBins::memory_bytes() const {
  return (bin_start.capacity() + members.capacity() + bin_of.capacity()) * sizeof(std::int32_t);
}

}  // namespace fluidbed
