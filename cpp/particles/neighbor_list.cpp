#include "particles/neighbor_list.hpp"

#include <omp.h>

#include <algorithm>

namespace fluidbed {

namespace {

// Partners of particle i among the particles of the stencil bins around its home bin.
// Appends them to `out` (unsorted) and returns how many.
FLUIDBED_INLINE std::int32_t collect_partners(std::int32_t i, const std::int32_t* sx, const std::int32_t* sy,
                                              const std::int32_t* sz, const double* x, const double* y,
                                              const double* z, const double* radius, const CellBins& bins,
                                              const BoxView& box, double reach, std::vector<std::int32_t>& out) {
  std::int32_t found = 0;
  for (int p = 0; p < sx[3]; ++p)
    for (int q = 0; q < sy[3]; ++q)
      for (int r = 0; r < sz[3]; ++r) {
        const std::int32_t bin = bins.linear(sx[p], sy[q], sz[r]);
        for (std::int32_t t = bins.bin_start[bin]; t < bins.bin_start[bin + 1]; ++t) {
          const std::int32_t j = bins.members[t];
          const double dx = box.separation(0, x[i], x[j]);
          const double dy = box.separation(1, y[i], y[j]);
          const double dz = box.separation(2, z[i], z[j]);
          const double range = radius[i] + radius[j] + reach;
          if (j != i && dx * dx + dy * dy + dz * dz < range * range) {
            out.push_back(j);
            ++found;
          }
        }
      }
  return found;
}

// Small rows (a handful of partners): insertion sort beats std::sort.
FLUIDBED_INLINE void sort_row(std::int32_t* row, std::int32_t n) {
  for (std::int32_t a = 1; a < n; ++a) {
    const std::int32_t v = row[a];
    std::int32_t b = a - 1;
    for (; b >= 0 && row[b] > v; --b) row[b + 1] = row[b];
    row[b + 1] = v;
  }
}

}  // namespace

// One search pass: each thread takes an equal share of the particles in bin order and appends
// their partners to a buffer of its own, noting where each particle's partners begin; then the rows
// are laid out in storage order (prefix sum) and copied into place, sorted.
void NeighborList::build(const double* position, const double* radius, index_t stride,
                         index_t count, const CellBins& bins, const BoxView& box, double reach) {
  const double* x = position;
  const double* y = position + stride;
  const double* z = position + 2 * stride;
  const int threads = count > parallel_threshold ? omp_get_max_threads() : 1;
  std::vector<std::vector<std::int32_t>> found(static_cast<std::size_t>(threads));
  std::vector<std::int32_t> local_start(static_cast<std::size_t>(count));
  std::vector<std::uint16_t> owner(static_cast<std::size_t>(count));
  row_start.assign(static_cast<std::size_t>(count + 1), 0);
  std::int32_t* start = row_start.data();
  const std::int32_t by = bins.bins[1], bz = bins.bins[2];
  // Particles in bin order, split evenly between threads (bins are not: a bed fills the bottom).
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num();
    std::vector<std::int32_t>& mine = found[static_cast<std::size_t>(t)];
    mine.reserve(static_cast<std::size_t>(8 * count / threads + 64));
#pragma omp for schedule(static)
    for (index_t m = 0; m < count; ++m) {
      const std::int32_t i = bins.members[m];
      const std::int32_t home = bins.bin_of[i];
      const std::int32_t a = home / (by * bz), b = (home / bz) % by, c = home % bz;
      local_start[i] = static_cast<std::int32_t>(mine.size());
      owner[i] = static_cast<std::uint16_t>(t);
      start[i + 1] = collect_partners(i, bins.neighbours_of[0].data() + 4 * a, bins.neighbours_of[1].data() + 4 * b,
                                      bins.neighbours_of[2].data() + 4 * c, x, y, z, radius, bins, box, reach, mine);
    }
  }
  for (index_t i = 0; i < count; ++i) start[i + 1] += start[i];
  partner.resize(static_cast<std::size_t>(start[count]));
  std::int32_t* out = partner.data();
  for_each(count, [&](index_t i) {
    const std::int32_t* from = found[owner[i]].data() + local_start[i];
    const std::int32_t n = start[i + 1] - start[i];
    std::copy(from, from + n, out + start[i]);
    sort_row(out + start[i], n);
  });
}

}  // namespace fluidbed
