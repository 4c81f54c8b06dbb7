#include "particles/neighbor_list.hpp"

#include <algorithm>

#include "core/parallel.hpp"

namespace fluidbed {

namespace {

struct Candidate {
  const double* x;
  const double* y;
  const double* z;
  const double* radius;
  const std::uint8_t* ghost;  // ghost rows (several ranks), or null
};

// One particle's search: its centre and reach, and the particle arrays and bin offsets as plain
// pointers. Held in locals: the appends could alias a
// struct reached by reference as far as the compiler knows, which would reload its fields for
// every candidate.
struct RowSearch {
  const double* x;
  const double* y;
  const double* z;
  const double* radius;
  const std::int32_t* start;  // bin offsets
  const std::uint8_t* skip;   // partners left out (ghosts, for a ghost row), or null
  double xi[3];
  double reach_i;

  FLUIDBED_INLINE RowSearch(std::int32_t i, const Candidate& c, const CellBins& bins, double reach)
      : x(c.x), y(c.y), z(c.z), radius(c.radius), start(bins.bin_start.data()),
        skip(c.ghost != nullptr && c.ghost[i] ? c.ghost : nullptr), xi{c.x[i], c.y[i], c.z[i]},
        reach_i(c.radius[i] + reach) {}

  // Whether candidate j lies within the reach. The separation uses the minimum image, since
  // centres may lie slightly outside a periodic side between builds.
  FLUIDBED_INLINE bool within(std::int32_t j, const BoxView& box) const {
    const double dx = box.separation(0, xi[0], x[j]);
    const double dy = box.separation(1, xi[1], y[j]);
    const double dz = box.separation(2, xi[2], z[j]);
    const double range = reach_i + radius[j];
    return dx * dx + dy * dy + dz * dz < range * range;
  }
  // Appends partner j (within the reach) with its image, unless it is skipped; returns 1 if appended.
  FLUIDBED_INLINE std::int32_t append(std::int32_t j, const BoxView& box, std::vector<std::int32_t>& partners,
                                      std::vector<std::uint8_t>& images) const {
    if (skip != nullptr && skip[j]) return 0;
    const double xj[3] = {x[j], y[j], z[j]};
    partners.push_back(j);
    images.push_back(box.image_of(xi, xj));
    return 1;
  }
  // Appends candidate j to the row if it lies within the reach; returns 1 if so.
  FLUIDBED_INLINE std::int32_t test(std::int32_t j, const BoxView& box, std::vector<std::int32_t>& partners,
                            std::vector<std::uint8_t>& images) const {
    return within(j, box) ? append(j, box, partners, images) : 0;
  }
  // The same for the consecutive rows begin to end - 1 (particles in bin order), in two passes
  // over chunks of them: the tests first, without a branch (a candidate is within the reach
  // about one time in three, which a branch mispredicts), collecting the hits; then the appends.
  FLUIDBED_INLINE std::int32_t test_rows(std::int32_t begin, std::int32_t end, const BoxView& box,
                                         std::vector<std::int32_t>& partners, std::vector<std::uint8_t>& images) const {
    constexpr std::int32_t chunk = 32;
    std::int32_t hits[chunk];
    std::int32_t found = 0;
    for (std::int32_t j0 = begin; j0 < end; j0 += chunk) {
      const std::int32_t stop = std::min(end, j0 + chunk);
      int n = 0;
      for (std::int32_t j = j0; j < stop; ++j) {
        hits[n] = j;
        n += within(j, box) ? 1 : 0;
      }
      for (int k = 0; k < n; ++k) found += append(hits[k], box, partners, images);
    }
    return found;
  }
};

// Partners j > i of particle i among the particles of the stencil bins around its home bin,
// appended to the buffers (unsorted); returns how many.
FLUIDBED_INLINE std::int32_t collect_partners(std::int32_t i, const std::int32_t* sx, const std::int32_t* sy,
                                              const std::int32_t* z_runs, const Candidate& c, const CellBins& bins,
                                              const BoxView& box, double reach, std::vector<std::int32_t>& partners,
                                              std::vector<std::uint8_t>& images) {
  RowSearch row(i, c, bins, reach);
  std::int32_t found = 0;
  const std::int32_t* members = bins.members.data();
  for (int p = 0; p < sx[CellBins::stencil_row - 1]; ++p)
    for (int q = 0; q < sy[CellBins::stencil_row - 1]; ++q) {
      const std::int32_t column = bins.linear(sx[p], sy[q], 0);
      for (int run = 0; run < z_runs[0]; ++run) {
        const std::int32_t end = row.start[column + z_runs[2 * run + 2] + 1];
        for (std::int32_t t = row.start[column + z_runs[2 * run + 1]]; t < end; ++t) {
          const std::int32_t j = members[t];
          if (j > i) found += row.test(j, box, partners, images);
        }
      }
    }
  return found;
}

// The same for particles stored in bin order (CellBins::sorted): j > i then means a later bin,
// or a later place in i's own bin, so only that half of the stencil is searched, each bin's
// members are a contiguous range of rows, and visiting the bins in ascending order appends the
// partners already sorted. The ranges of rows to search are the same for every particle of a
// bin, so they are found once per bin (LaterRanges), not once per particle, and ranges that
// follow one another in storage are searched as one (in a bed one particle thick, the three
// bins of the next column, and the home bin with the next along y): fewer short loops, whose
// exits a branch predictor misses.
struct LaterRanges {
  static constexpr int most = 9 * 2;  // 3 x 3 columns, up to two runs of bins along z each
  std::int32_t begin[most], end[most];
  int count = 0;
  int home = -1;  // the range holding the bin's own rows: searched from the row after i's

  // The ranges of the half stencil of the bin in column home_column at z coordinate home_z.
  FLUIDBED_INLINE void find(std::int32_t home_column, std::int32_t home_z, const std::int32_t* sx,
                            const std::int32_t* sy, const std::int32_t* z_runs, const CellBins& bins) {
    const std::int32_t* start = bins.bin_start.data();
    count = 0;
    home = -1;
    for (int p = 0; p < sx[CellBins::stencil_row - 1]; ++p)
      for (int q = 0; q < sy[CellBins::stencil_row - 1]; ++q) {
        const std::int32_t column_index = sx[p] * bins.bins[1] + sy[q];
        if (column_index < home_column) continue;
        const bool in_home_column = column_index == home_column;
        const std::int32_t column = column_index * bins.bins[2];
        for (int run = 0; run < z_runs[0]; ++run) {
          const std::int32_t first = z_runs[2 * run + 1], last = z_runs[2 * run + 2];
          if (in_home_column && last < home_z) continue;
          const std::int32_t b = start[column + first], e = start[column + last + 1];
          if (in_home_column && first <= home_z) {  // the first range (earlier columns are skipped)
            home = count;
          } else if (b == e) {
            continue;
          } else if (count > 0 && b == end[count - 1]) {  // rows right after the last range's:
            end[count - 1] = e;                            // one range (a 2-D bed's next columns)
            continue;
          }
          begin[count] = b;
          end[count] = e;
          ++count;
        }
      }
  }

  // Partners j > i of particle i (of this bin), appended to the buffers; returns how many.
  FLUIDBED_INLINE std::int32_t search(std::int32_t i, const RowSearch& row, const BoxView& box,
                                      std::vector<std::int32_t>& partners, std::vector<std::uint8_t>& images) const {
    std::int32_t found = 0;
    for (int k = 0; k < count; ++k) found += row.test_rows(k == home ? i + 1 : begin[k], end[k], box, partners, images);
    return found;
  }
};

// Small rows (a handful of partners): insertion sort beats std::sort.
FLUIDBED_INLINE void sort_row(std::int32_t* row, std::uint8_t* image, std::int32_t n) {
  for (std::int32_t a = 1; a < n; ++a) {
    const std::int32_t v = row[a];
    const std::uint8_t w = image[a];
    std::int32_t b = a - 1;
    for (; b >= 0 && row[b] > v; --b) {
      row[b + 1] = row[b];
      image[b + 1] = image[b];
    }
    row[b + 1] = v;
    image[b + 1] = w;
  }
}

}  // namespace

// A pair of two ghosts is left out: no rank's own particle feels it here (its owners list it).
// One search pass: the threads take the blocks in turn; each block's rows (storage order, which
// the sort makes bin order) append their partners to the block's own arrays, where they stay.
// The row offsets are then a prefix sum.
void NeighborList::build(const double* position, const double* radius, index_t stride,
                         index_t count, const CellBins& bins, const BoxView& box, double reach,
                         int thread_count, const std::uint8_t* ghost) {
  threads = count > parallel_threshold ? std::max(1, thread_count) : 1;
  blocks = count > parallel_threshold ? blocks_per_thread * threads : 1;
  block_start.resize(static_cast<std::size_t>(blocks + 1));
  for (int b = 0; b <= blocks; ++b) block_start[static_cast<std::size_t>(b)] = static_cast<std::int32_t>(count * b / blocks);
  block_partner.resize(static_cast<std::size_t>(blocks));
  block_image.resize(static_cast<std::size_t>(blocks));
  row_start.resize(static_cast<std::size_t>(count + 1));
  row_start[0] = 0;
  std::int32_t* start = row_start.data();
  const Candidate c{position, position + stride, position + 2 * stride, radius, ghost};
  for_each_block(blocks, threads, [&](int b) {
    // Work on local vectors: the vectors' own bookkeeping sits side by side in memory, and
    // appending through it from two threads would share a cache line on every push_back.
    std::vector<std::int32_t> partners = std::move(block_partner[static_cast<std::size_t>(b)]);
    std::vector<std::uint8_t> images = std::move(block_image[static_cast<std::size_t>(b)]);
    partners.clear();
    images.clear();
    LaterRanges ranges;
    std::int32_t ranges_bin = -1;
    for (std::int32_t i = block_start[static_cast<std::size_t>(b)]; i < block_start[static_cast<std::size_t>(b) + 1]; ++i) {
      // The home bin from the position, as assign() found it (no divisions of its index).
      const std::int32_t a = bins.bin_coordinate(0, c.x[i]), q = bins.bin_coordinate(1, c.y[i]),
                         r = bins.bin_coordinate(2, c.z[i]);
      const std::int32_t* sx = bins.neighbours_of[0].data() + CellBins::stencil_row * a;
      const std::int32_t* sy = bins.neighbours_of[1].data() + CellBins::stencil_row * q;
      const std::int32_t* runs = bins.z_runs.data() + 5 * r;
      if (bins.sorted) {
        const std::int32_t bin = bins.linear(a, q, r);
        if (bin != ranges_bin) {
          ranges.find(a * bins.bins[1] + q, r, sx, sy, runs, bins);
          ranges_bin = bin;
        }
        start[i + 1] = ranges.search(i, RowSearch(i, c, bins, reach), box, partners, images);
      } else {
        const auto before = static_cast<std::int32_t>(partners.size());
        const std::int32_t n = collect_partners(i, sx, sy, runs, c, bins, box, reach, partners, images);
        sort_row(partners.data() + before, images.data() + before, n);
        start[i + 1] = n;
      }
    }
    block_partner[static_cast<std::size_t>(b)] = std::move(partners);
    block_image[static_cast<std::size_t>(b)] = std::move(images);
  });
  for (index_t i = 0; i < count; ++i) start[i + 1] += start[i];
  find_cross_entries();
}

// Cross entries of each block in entry order; then, per block, the cross entries that point
// into it, in the same (ascending-row) order.
void NeighborList::find_cross_entries() {
  cross_start.assign(static_cast<std::size_t>(blocks + 1), 0);
  cross_entry.clear();
  cross_row.clear();
  cross_partner.clear();
  for (int b = 0; b < blocks; ++b) {
    const std::int32_t end = block_start[static_cast<std::size_t>(b) + 1];
    const std::int32_t* partner = block_partner[static_cast<std::size_t>(b)].data();
    const std::int32_t base = block_entry_start(b);
    for (std::int32_t i = block_start[static_cast<std::size_t>(b)]; i < end; ++i)
      for (std::int32_t m = row_start[static_cast<std::size_t>(i)]; m < row_start[static_cast<std::size_t>(i) + 1]; ++m)
        if (partner[m - base] >= end) {
          cross_entry.push_back(m);
          cross_row.push_back(i);
          cross_partner.push_back(partner[m - base]);
        }
    cross_start[static_cast<std::size_t>(b) + 1] = static_cast<std::int32_t>(cross_entry.size());
  }
  incoming_start.assign(static_cast<std::size_t>(blocks + 1), 0);
  incoming.clear();
  for (int b = 1; b < blocks; ++b) {
    const std::int32_t lo = block_start[static_cast<std::size_t>(b)], hi = block_start[static_cast<std::size_t>(b) + 1];
    for (std::int32_t k = 0; k < cross_start[static_cast<std::size_t>(b)]; ++k) {
      const std::int32_t j = cross_partner[static_cast<std::size_t>(k)];
      if (j >= lo && j < hi) incoming.push_back(k);
    }
    incoming_start[static_cast<std::size_t>(b) + 1] = static_cast<std::int32_t>(incoming.size());
  }
}

void NeighborList::gather_entries(std::vector<std::int32_t>& partner, std::vector<std::uint8_t>& image) const {
  partner.clear();
  image.clear();
  for (int b = 0; b < blocks; ++b) {
    partner.insert(partner.end(), block_partner[static_cast<std::size_t>(b)].begin(), block_partner[static_cast<std::size_t>(b)].end());
    image.insert(image.end(), block_image[static_cast<std::size_t>(b)].begin(), block_image[static_cast<std::size_t>(b)].end());
  }
}

std::size_t NeighborList::memory_bytes() const {
  std::size_t bytes = row_start.capacity() * sizeof(std::int32_t);
  for (const auto& v : block_partner) bytes += v.capacity() * sizeof(std::int32_t);
  for (const auto& v : block_image) bytes += v.capacity();
  bytes += (cross_entry.capacity() + cross_row.capacity() + cross_partner.capacity() + incoming.capacity()) *
           sizeof(std::int32_t);
  return bytes;
}

}  // namespace fluidbed
