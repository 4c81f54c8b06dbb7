#include "particles/neighbor_list.hpp"

#include <algorithm>

namespace fluidbed {

namespace {

// Visit every candidate j of particle i (all particles in the stencil bins, except i) that lies
// within r_i + r_j + reach, calling visit(j).
template <class Visit>
inline void for_each_candidate(index_t i, const double* x, const double* y, const double* z,
                               const double* radius, const CellBins& bins, const BoxView& box,
                               double reach, Visit&& visit) {
  std::int32_t sx[3], sy[3], sz[3];
  const int nx = bins.stencil(0, bins.bin_coordinate(0, x[i]), sx);
  const int ny = bins.stencil(1, bins.bin_coordinate(1, y[i]), sy);
  const int nz = bins.stencil(2, bins.bin_coordinate(2, z[i]), sz);
  for (int a = 0; a < nx; ++a)
    for (int b = 0; b < ny; ++b)
      for (int c = 0; c < nz; ++c) {
        const std::int32_t bin = bins.linear(sx[a], sy[b], sz[c]);
        for (std::int32_t m = bins.bin_start[bin]; m < bins.bin_start[bin + 1]; ++m) {
          const std::int32_t j = bins.members[m];
          if (j == i) continue;
          const double dx = box.separation(0, x[i], x[j]);
          const double dy = box.separation(1, y[i], y[j]);
          const double dz = box.separation(2, z[i], z[j]);
          const double range = radius[i] + radius[j] + reach;
          if (dx * dx + dy * dy + dz * dz < range * range) visit(j);
        }
      }
}

}  // namespace

void NeighborList::build(const double* position, const double* radius, index_t stride,
                         index_t count, const CellBins& bins, const BoxView& box, double reach) {
  const double* x = position;
  const double* y = position + stride;
  const double* z = position + 2 * stride;
  row_start.assign(static_cast<std::size_t>(count + 1), 0);
  std::int32_t* start = row_start.data();
  for_each(count, [&](index_t i) {
    std::int32_t n = 0;
    for_each_candidate(i, x, y, z, radius, bins, box, reach, [&](std::int32_t) { ++n; });
    start[i + 1] = n;
  });
  for (index_t i = 0; i < count; ++i) start[i + 1] += start[i];
  partner.resize(static_cast<std::size_t>(start[count]));
  std::int32_t* out = partner.data();
  for_each(count, [&](index_t i) {
    std::int32_t* row = out + start[i];
    std::int32_t n = 0;
    for_each_candidate(i, x, y, z, radius, bins, box, reach, [&](std::int32_t j) { row[n++] = j; });
    std::sort(row, row + n);
  });
}

}  // namespace fluidbed
