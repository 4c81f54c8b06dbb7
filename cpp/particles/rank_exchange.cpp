#include "particles/rank_exchange.hpp"

#ifdef FLUIDBED_WITH_MPI
#include <omp.h>

#include <bit>
#include <cmath>
#include <stdexcept>
#include <string>

namespace fluidbed {

namespace {

// The allocated per-particle arrays of a store, as one record per particle: three-component
// arrays, then one-component ones, then the id (its bits carried in a double).
struct Fields {
  std::vector<std::vector<double>*> vectors, scalars;
  bool keyed = false;  // the order key follows the id
  int width() const { return static_cast<int>(3 * vectors.size() + scalars.size() + 1 + keyed); }
};

Fields fields_of(ParticleStore& s) {
  Fields f;
  f.vectors = {&s.position, &s.velocity, &s.force, &s.velocity_stage};
  if (s.has_position_stage()) f.vectors.push_back(&s.position_stage);
  f.scalars = {&s.radius, &s.inverse_mass};
  f.keyed = s.keyed;
  if (s.has_fluid()) {
    for (auto* v : {&s.fluid.velocity, &s.fluid.stress_force, &s.fluid.exchange_force}) f.vectors.push_back(v);
    for (auto* v : {&s.fluid.volume_fraction, &s.fluid.drag_coefficient, &s.fluid.drag_coefficient_now})
      f.scalars.push_back(v);
  }
  return f;
}

void pack_record(const Fields& f, const ParticleStore& s, index_t row, double* out) {
  const index_t n = s.count;
  for (const auto* v : f.vectors)
    for (int c = 0; c < 3; ++c) *out++ = (*v)[static_cast<std::size_t>(c * n + row)];
  for (const auto* v : f.scalars) *out++ = (*v)[static_cast<std::size_t>(row)];
  *out++ = std::bit_cast<double>(s.id[static_cast<std::size_t>(row)]);
  if (f.keyed) *out = std::bit_cast<double>(s.order_key[static_cast<std::size_t>(row)]);
}

void unpack_record(const Fields& f, ParticleStore& s, index_t row, const double* in) {
  const index_t n = s.count;
  for (auto* v : f.vectors)
    for (int c = 0; c < 3; ++c) (*v)[static_cast<std::size_t>(c * n + row)] = *in++;
  for (auto* v : f.scalars) (*v)[static_cast<std::size_t>(row)] = *in++;
  s.id[static_cast<std::size_t>(row)] = std::bit_cast<std::int64_t>(*in++);
  if (f.keyed) s.order_key[static_cast<std::size_t>(row)] = std::bit_cast<std::int64_t>(*in);
}

// A ghost's record at a build: what the neighbour search and the sort read.
constexpr int border_width = 7;  // position, radius, inverse mass, id, order key

}  // namespace

RankExchange::RankExchange(const Decomposition& decomposition, const Box& box, int rank, MPI_Comm comm)
    : decomposition_(decomposition), box_(box), rank_(rank), comm_(comm), coordinate_(decomposition.coordinates(rank)) {
  int size = 0;
  MPI_Comm_size(comm_, &size);
  if (size != decomposition_.rank_count())
    throw std::invalid_argument("the decomposition has " + std::to_string(decomposition_.rank_count()) +
                                " blocks but the run has " + std::to_string(size) + " ranks");
  for (int d = 0; d < 3; ++d)
    if (decomposition_.periodic[d] != box_.periodic[d])
      throw std::invalid_argument("the decomposition and the box disagree on which directions are periodic");
}

// Along each cut direction, the bins that block b's particles can fall in (one bin of margin
// for round-off at its faces) and the stencil's reach beyond them.
std::array<BinWindow, 3> RankExchange::windows(const std::array<std::int32_t, 3>& global_bins, double bin_size_x,
                                               double bin_size_y, double bin_size_z) {
  global_bins_ = global_bins;
  const double bin_size[3] = {bin_size_x, bin_size_y, bin_size_z};
  static const char* axis = "xyz";
  for (int d = 0; d < 3; ++d) {
    block_windows_[d].clear();
    if (decomposition_.blocks[d] == 1) continue;
    const std::int32_t n = global_bins[d], reach = CellBins::stencil_reach[d];
    const double cell = box_.length[d] / static_cast<double>(decomposition_.cells[d]);
    for (int b = 0; b < decomposition_.blocks[d]; ++b) {
      const double x0 = cell * static_cast<double>(decomposition_.first_cell(d, b));
      const double x1 = cell * static_cast<double>(decomposition_.end_cell(d, b));
      if (x1 - x0 < (reach + 2) * bin_size[d])
        throw std::invalid_argument(std::string("a block along ") + axis[d] + " is " + std::to_string(x1 - x0) +
                                    " m wide, less than the " + std::to_string((reach + 2) * bin_size[d]) +
                                    " m that the particles' contact reach needs: use fewer ranks along " + axis[d]);
      std::int32_t lo = static_cast<std::int32_t>(std::floor(x0 / bin_size[d])) - 1 - reach;
      std::int32_t hi = static_cast<std::int32_t>(std::floor(x1 / bin_size[d])) + 1 + reach;  // exclusive
      if (!box_.periodic[d]) lo = std::max(lo, 0), hi = std::min(hi, n);
      if (hi - lo > n)
        throw std::invalid_argument(std::string("too many ranks along ") + axis[d] + " for the particles' contact reach: " +
                                    "a block and its ghost layer would wrap around the box");
      block_windows_[d].push_back({lo, hi - lo});
    }
  }
  std::array<BinWindow, 3> mine{};
  for (int d = 0; d < 3; ++d)
    if (decomposition_.blocks[d] > 1) mine[d] = block_windows_[d][static_cast<std::size_t>(coordinate_[d])];
  return mine;
}

int RankExchange::block_along(int d, double x) const { return block_of_centre(decomposition_, box_, d, x); }

bool RankExchange::in_window(int d, int block, std::int32_t global_bin) const {
  const BinWindow& w = block_windows_[d][static_cast<std::size_t>(block)];
  std::int32_t t = global_bin - w.lo;
  if (box_.periodic[d]) {
    const std::int32_t n = global_bins_[d];
    t = ((t % n) + n) % n;
  }
  return t >= 0 && t < w.extent;
}

// The distinct ranks across the low and high sides along d (one when both are the same rank,
// none at walls).
std::vector<RankExchange::Link> RankExchange::neighbours_along(int d) const {
  std::vector<Link> links;
  for (bool high : {false, true}) {
    if (decomposition_.side(rank_, d, high) != SideKind::neighbor) continue;
    const int q = decomposition_.neighbor(rank_, d, high);
    if (!links.empty() && links[0].rank == q) continue;
    Link link;
    link.rank = q;
    link.block = decomposition_.coordinates(q)[d];
    links.push_back(link);
  }
  return links;
}

// Exchange one buffer with each linked rank; without known sizes, the counts go first.
void RankExchange::swap(std::vector<Link>& links, std::vector<std::vector<double>>& send,
                        std::vector<std::vector<double>>& recv, bool sizes_known, int tag) {
  const auto n = links.size();
  std::vector<MPI_Request> requests;
  requests.reserve(2 * n);
  if (!sizes_known) {
    std::vector<long long> outgoing(n), incoming(n);
    for (std::size_t k = 0; k < n; ++k) {
      outgoing[k] = static_cast<long long>(send[k].size());
      requests.emplace_back();
      MPI_Irecv(&incoming[k], 1, MPI_LONG_LONG, links[k].rank, tag, comm_, &requests.back());
    }
    for (std::size_t k = 0; k < n; ++k) {
      requests.emplace_back();
      MPI_Isend(&outgoing[k], 1, MPI_LONG_LONG, links[k].rank, tag, comm_, &requests.back());
    }
    MPI_Waitall(static_cast<int>(requests.size()), requests.data(), MPI_STATUSES_IGNORE);
    requests.clear();
    for (std::size_t k = 0; k < n; ++k) recv[k].resize(static_cast<std::size_t>(incoming[k]));
  }
  for (std::size_t k = 0; k < n; ++k) {
    requests.emplace_back();
    MPI_Irecv(recv[k].data(), static_cast<int>(recv[k].size()), MPI_DOUBLE, links[k].rank, tag + 1, comm_, &requests.back());
  }
  for (std::size_t k = 0; k < n; ++k) {
    requests.emplace_back();
    MPI_Isend(send[k].data(), static_cast<int>(send[k].size()), MPI_DOUBLE, links[k].rank, tag + 1, comm_, &requests.back());
  }
  MPI_Waitall(static_cast<int>(requests.size()), requests.data(), MPI_STATUSES_IGNORE);
}

// Records (width doubles each, position first) that left this block along d go to the
// neighbour holding them; arrivals are appended.
void RankExchange::migrate(std::vector<double>& own, int width, int d) {
  std::vector<Link> links = neighbours_along(d);
  std::vector<std::vector<double>> send(links.size()), recv(links.size());
  std::vector<double> stay;
  stay.reserve(own.size());
  const int mine = coordinate_[d], blocks = decomposition_.blocks[d];
  const std::size_t count = own.size() / static_cast<std::size_t>(width);
  for (std::size_t r = 0; r < count; ++r) {
    const double* record = own.data() + r * static_cast<std::size_t>(width);
    const int b = block_along(d, record[d]);
    std::vector<double>* to = &stay;
    if (b != mine) {
      to = nullptr;
      for (std::size_t k = 0; k < links.size(); ++k)
        if (links[k].block == b) to = &send[k];
      if (to == nullptr)
        throw std::runtime_error("particle " + std::to_string(std::bit_cast<std::int64_t>(record[width - 1 - fields_keyed_])) +
                                 " moved from block " + std::to_string(mine) + " to block " + std::to_string(b) + " of " +
                                 std::to_string(blocks) + " along direction " + std::to_string(d) +
                                 " between two list builds: farther than the next block");
      ++traffic_.migrated;
    }
    to->insert(to->end(), record, record + width);
  }
  swap(links, send, recv, false, 100 + 4 * d);
  own = std::move(stay);
  for (const auto& r : recv) own.insert(own.end(), r.begin(), r.end());
}

void RankExchange::redistribute(ParticleStore& store, const CellBins& bins) {
  const double start = omp_get_wtime();
  Fields fields = fields_of(store);
  const int width = fields.width();
  fields_keyed_ = fields.keyed ? 1 : 0;
  // The rank's own particles as records, centres folded into the box (as one rank does).
  std::vector<double> own;
  own.reserve(static_cast<std::size_t>(store.count * width));
  std::vector<double> record(static_cast<std::size_t>(width));
  for (index_t i = 0; i < store.count; ++i) {
    if (!store.ghost.empty() && store.ghost[static_cast<std::size_t>(i)]) continue;
    pack_record(fields, store, i, record.data());
    for (int d = 0; d < 3; ++d) {
      double& x = record[static_cast<std::size_t>(d)];
      if (box_.periodic[d] && !(x >= box_.lo[d] && x < box_.hi(d))) x = wrap_periodic(x, box_.lo[d], box_.length[d]);
    }
    own.insert(own.end(), record.begin(), record.end());
  }
  for (int d = 0; d < 3; ++d)
    if (decomposition_.blocks[d] > 1) migrate(own, width, d);
  const auto owned = static_cast<index_t>(own.size() / static_cast<std::size_t>(width));

  // Ghosts, direction by direction: rows [0, owned) are the own records, then the ghosts.
  std::vector<double> ghosts;  // border records
  auto position_of = [&](index_t row, int d) {
    return row < owned ? own[static_cast<std::size_t>(row * width + d)]
                       : ghosts[static_cast<std::size_t>((row - owned) * border_width + d)];
  };
  for (int d = 0; d < 3; ++d) {
    links_[d].clear();
    if (decomposition_.blocks[d] == 1) continue;
    std::vector<Link> links = neighbours_along(d);
    std::vector<std::vector<double>> send(links.size()), recv(links.size());
    const index_t present = owned + static_cast<index_t>(ghosts.size() / border_width);
    for (std::size_t k = 0; k < links.size(); ++k)
      for (index_t row = 0; row < present; ++row) {
        if (!in_window(d, links[k].block, bins.global_coordinate(d, position_of(row, d)))) continue;
        links[k].send.push_back(static_cast<std::int32_t>(row));
        if (row < owned) {
          const double* r = own.data() + row * width;
          // position, then radius, inverse mass, id and key, which follow the vectors in a record
          const std::size_t scalars = 3 * fields.vectors.size(), id_at = scalars + fields.scalars.size();
          send[k].insert(send[k].end(), {r[0], r[1], r[2], r[scalars], r[scalars + 1], r[id_at],
                                         fields.keyed ? r[id_at + 1] : 0.0});
        } else {
          const double* g = ghosts.data() + (row - owned) * border_width;
          send[k].insert(send[k].end(), g, g + border_width);
        }
      }
    swap(links, send, recv, false, 200 + 4 * d);
    for (std::size_t k = 0; k < links.size(); ++k) {
      const auto first = owned + static_cast<index_t>(ghosts.size() / border_width);
      const auto arrived = static_cast<index_t>(recv[k].size() / border_width);
      for (index_t g = 0; g < arrived; ++g) links[k].recv.push_back(static_cast<std::int32_t>(first + g));
      ghosts.insert(ghosts.end(), recv[k].begin(), recv[k].end());
    }
    links_[d] = std::move(links);
  }
  const auto ghost_count = static_cast<index_t>(ghosts.size() / border_width);
  traffic_.ghosts += ghost_count;

  // The new store: own records, then ghosts (sorted into canonical order by the caller).
  store.resize(owned + ghost_count);
  if (store.has_fluid()) store.enable_fluid();
  fields = fields_of(store);
  for (index_t i = 0; i < owned; ++i) unpack_record(fields, store, i, own.data() + i * width);
  const index_t n = store.count;
  for (index_t g = 0; g < ghost_count; ++g) {
    const index_t i = owned + g;
    const double* r = ghosts.data() + g * border_width;
    for (int c = 0; c < 3; ++c) store.position[static_cast<std::size_t>(c * n + i)] = r[c];
    store.radius[static_cast<std::size_t>(i)] = r[3];
    store.inverse_mass[static_cast<std::size_t>(i)] = r[4];
    store.id[static_cast<std::size_t>(i)] = std::bit_cast<std::int64_t>(r[5]);
    if (store.keyed) store.order_key[static_cast<std::size_t>(i)] = std::bit_cast<std::int64_t>(r[6]);
  }
  store.ghost.assign(static_cast<std::size_t>(n), 0);
  std::fill(store.ghost.begin() + owned, store.ghost.end(), 1);
  traffic_.seconds += omp_get_wtime() - start;
}

void RankExchange::permuted(const std::vector<std::int32_t>& order) {
  std::vector<std::int32_t> new_row(order.size());
  for (std::size_t r = 0; r < order.size(); ++r) new_row[static_cast<std::size_t>(order[r])] = static_cast<std::int32_t>(r);
  for (auto& links : links_)
    for (auto& link : links) {
      for (auto& row : link.send) row = new_row[static_cast<std::size_t>(row)];
      for (auto& row : link.recv) row = new_row[static_cast<std::size_t>(row)];
    }
}

void RankExchange::refresh(ParticleStore& store, std::initializer_list<std::vector<double>*> arrays) {
  const double start = omp_get_wtime();
  const index_t n = store.count;
  const auto per_row = 3 * arrays.size();
  for (int d = 0; d < 3; ++d) {
    auto& links = links_[d];
    if (links.empty()) continue;
    std::vector<std::vector<double>> send(links.size()), recv(links.size());
    for (std::size_t k = 0; k < links.size(); ++k) {
      send[k].resize(links[k].send.size() * per_row);
      double* out = send[k].data();
      for (std::int32_t row : links[k].send)
        for (const auto* a : arrays)
          for (int c = 0; c < 3; ++c) *out++ = (*a)[static_cast<std::size_t>(c * n + row)];
      recv[k].resize(links[k].recv.size() * per_row);
    }
    swap(links, send, recv, true, 300 + 4 * d);
    for (std::size_t k = 0; k < links.size(); ++k) {
      const double* in = recv[k].data();
      for (std::int32_t row : links[k].recv)
        for (auto* a : arrays)
          for (int c = 0; c < 3; ++c) (*a)[static_cast<std::size_t>(c * n + row)] = *in++;
      traffic_.refreshed_values += static_cast<std::int64_t>(recv[k].size());
    }
  }
  traffic_.seconds += omp_get_wtime() - start;
}

void RankExchange::max_all(double* values, int n) const {
  MPI_Allreduce(MPI_IN_PLACE, values, n, MPI_DOUBLE, MPI_MAX, comm_);
}

void RankExchange::sum_all(double* values, int n) const {
  MPI_Allreduce(MPI_IN_PLACE, values, n, MPI_DOUBLE, MPI_SUM, comm_);
}

}  // namespace fluidbed
#endif
