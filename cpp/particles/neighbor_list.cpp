#include "particles/neighbor_list.hpp"

#include <algorithm>

namespace fluidbed {

namespace {

// For every particle i (visited bin by bin, so the bin's stencil is worked out once), call
// visit(i, j) for each other particle j in the stencil bins within r_i + r_j + reach.
template <class Visit>
void for_each_close_pair(const double* x, const double* y, const double* z, const double* radius,
                         const CellBins& bins, const BoxView& box, double reach, Visit&& visit) {
  const std::int32_t bx = bins.bins[0], by = bins.bins[1], bz = bins.bins[2];
#pragma omp parallel for collapse(2) schedule(dynamic, 16)
  for (std::int32_t a = 0; a < bx; ++a)
    for (std::int32_t b = 0; b < by; ++b) {
      std::int32_t sx[3], sy[3];
      const int nx = bins.stencil(0, a, sx);
      const int ny = bins.stencil(1, b, sy);
      for (std::int32_t c = 0; c < bz; ++c) {
        std::int32_t sz[3];
        const int nz = bins.stencil(2, c, sz);
        const std::int32_t home = bins.linear(a, b, c);
        for (std::int32_t m = bins.bin_start[home]; m < bins.bin_start[home + 1]; ++m) {
          const std::int32_t i = bins.members[m];
          for (int p = 0; p < nx; ++p)
            for (int q = 0; q < ny; ++q)
              for (int r = 0; r < nz; ++r) {
                const std::int32_t bin = bins.linear(sx[p], sy[q], sz[r]);
                for (std::int32_t t = bins.bin_start[bin]; t < bins.bin_start[bin + 1]; ++t) {
                  const std::int32_t j = bins.members[t];
                  const double dx = box.separation(0, x[i], x[j]);
                  const double dy = box.separation(1, y[i], y[j]);
                  const double dz = box.separation(2, z[i], z[j]);
                  const double range = radius[i] + radius[j] + reach;
                  if (j != i && dx * dx + dy * dy + dz * dz < range * range) visit(i, j);
                }
              }
        }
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
  for_each_close_pair(x, y, z, radius, bins, box, reach, [=](std::int32_t i, std::int32_t) { ++start[i + 1]; });
  for (index_t i = 0; i < count; ++i) start[i + 1] += start[i];
  partner.resize(static_cast<std::size_t>(start[count]));
  std::vector<std::int32_t> filled(static_cast<std::size_t>(count), 0);
  std::int32_t* out = partner.data();
  std::int32_t* fill = filled.data();
  for_each_close_pair(x, y, z, radius, bins, box, reach,
                      [=](std::int32_t i, std::int32_t j) { out[start[i] + fill[i]++] = j; });
  for_each(count, [=](index_t i) { std::sort(out + start[i], out + start[i + 1]); });
}

}  // namespace fluidbed
