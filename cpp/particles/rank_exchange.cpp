#include "particles/rank_exchange.hpp"

#ifdef FLUIDBED_WITH_MPI
#include <omp.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <stdexcept>
#include <string>

namespace fluidbed {

// The allocated per-particle arrays of a store, as one record per particle: three-component
// arrays, then one-component ones, then the id and the order key (their bits carried in doubles).
struct ExchangeFields {
  std::vector<std::vector<double>*> vectors, scalars;
  // Arrays of `wide_components` components each (the walls' springs of a rotating particle), and
  // byte arrays (which walls it touches), each carried in one double.
  std::vector<std::vector<double>*> wides;
  int wide_components = 0;
  std::vector<std::vector<std::uint8_t>*> bytes;
  bool keyed = false;  // the order key follows the id
  int id_offset() const {
    return static_cast<int>(3 * vectors.size() + scalars.size() + wide_components * wides.size() + bytes.size());
  }
  int width() const { return id_offset() + 1 + keyed; }
};

namespace {

ExchangeFields fields_of(ParticleStore& s) {
  ExchangeFields f;
  f.vectors = {&s.position, &s.velocity, &s.force, &s.velocity_stage};
  if (s.has_position_stage()) f.vectors.push_back(&s.position_stage);
  f.scalars = {&s.radius, &s.inverse_mass};
  f.keyed = s.keyed;
  if (s.has_fluid()) {
    for (auto* v : {&s.fluid.velocity, &s.fluid.stress_force, &s.fluid.exchange_force}) f.vectors.push_back(v);
    for (auto* v : {&s.fluid.volume_fraction, &s.fluid.drag_coefficient, &s.fluid.drag_coefficient_now})
      f.scalars.push_back(v);
    if (s.fluid.polydisperse) f.scalars.push_back(&s.fluid.mean_diameter);
  }
  if (s.has_rotation()) {  // a particle's spin and its walls' springs go with it
    for (auto* v : {&s.angular_velocity, &s.angular_velocity_stage, &s.torque}) f.vectors.push_back(v);
    f.wide_components = wall_springs;
    f.wides = {&s.wall_shear};
    if (s.spring_stages) f.wides.push_back(&s.wall_shear_stage);
    if (s.rolling_enabled) f.wides.push_back(&s.wall_roll);
    if (s.rolling_enabled && s.spring_stages) f.wides.push_back(&s.wall_roll_stage);
    f.bytes = {&s.wall_contacts};
  }
  return f;
}

void pack_record(const ExchangeFields& f, const ParticleStore& s, index_t row, double* out) {
  const index_t n = s.count;
  for (const auto* v : f.vectors)
    for (int c = 0; c < 3; ++c) *out++ = (*v)[static_cast<std::size_t>(c * n + row)];
  for (const auto* v : f.scalars) *out++ = (*v)[static_cast<std::size_t>(row)];
  for (const auto* v : f.wides)
    for (int c = 0; c < f.wide_components; ++c) *out++ = (*v)[static_cast<std::size_t>(c * n + row)];
  for (const auto* v : f.bytes) *out++ = static_cast<double>((*v)[static_cast<std::size_t>(row)]);
  *out++ = std::bit_cast<double>(s.id[static_cast<std::size_t>(row)]);
  if (f.keyed) *out = std::bit_cast<double>(s.order_key[static_cast<std::size_t>(row)]);
}

void unpack_record(const ExchangeFields& f, ParticleStore& s, index_t row, const double* in) {
  const index_t n = s.count;
  for (auto* v : f.vectors)
    for (int c = 0; c < 3; ++c) (*v)[static_cast<std::size_t>(c * n + row)] = *in++;
  for (auto* v : f.scalars) (*v)[static_cast<std::size_t>(row)] = *in++;
  for (auto* v : f.wides)
    for (int c = 0; c < f.wide_components; ++c) (*v)[static_cast<std::size_t>(c * n + row)] = *in++;
  for (auto* v : f.bytes) (*v)[static_cast<std::size_t>(row)] = static_cast<std::uint8_t>(*in++);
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

// Along each cut direction, the bins that block b's particles can fall in and the stencil's
// reach beyond them.
std::array<BinWindow, 3> RankExchange::windows(const std::array<std::int32_t, 3>& global_bins, double bin_size_x,
                                               double bin_size_y, double bin_size_z, double reach) {
  global_bins_ = global_bins;
  reach_ = reach;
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
      // every bin that meets the block, widened by a hair for round-off at its faces
      const double hair = 1e-9 * box_.length[d];
      std::int32_t lo = static_cast<std::int32_t>(std::floor((x0 - hair) / bin_size[d])) - reach;
      std::int32_t hi = static_cast<std::int32_t>(std::floor((x1 + hair) / bin_size[d])) + 1 + reach;  // exclusive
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

// Whether a centre (folded into the box) lies within the list's reach of `block` along d: then
// some pair of it with a particle of that block may be listed.
bool RankExchange::within_reach(int d, int block, double x) const {
  const double cell = box_.length[d] / static_cast<double>(decomposition_.cells[d]);
  const double x0 = box_.lo[d] + cell * static_cast<double>(decomposition_.first_cell(d, block));
  const double x1 = box_.lo[d] + cell * static_cast<double>(decomposition_.end_cell(d, block));
  const double hair = 1e-9 * box_.length[d];  // round-off at the faces
  double below = x0 - x, above = x - x1;
  if (box_.periodic[d]) {  // the nearer image on either side
    if (below < 0.0) below += box_.length[d];
    if (above < 0.0) above += box_.length[d];
    return std::min(below, above) < reach_ + hair;
  }
  return std::max({below, above, 0.0}) < reach_ + hair;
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

// Particles that left this block along d go to the neighbour holding them: kept rows of the
// store and records that arrived along earlier directions (width doubles each, position
// first); arrivals are appended to `arrived`.
void RankExchange::migrate(const ParticleStore& store, const ExchangeFields& fields, std::vector<std::int32_t>& keep,
                           std::vector<double>& arrived, int d) {
  const int width = fields.width();
  std::vector<Link> links = neighbours_along(d);
  std::vector<std::vector<double>> send(links.size()), recv(links.size());
  const int mine = coordinate_[d];
  auto destination = [&](int b, std::int64_t id) -> std::vector<double>* {
    for (std::size_t k = 0; k < links.size(); ++k)
      if (links[k].block == b) return &send[k];
    throw std::runtime_error("particle " + std::to_string(id) + " moved from block " + std::to_string(mine) + " to block " +
                             std::to_string(b) + " of " + std::to_string(decomposition_.blocks[d]) + " along direction " +
                             std::to_string(d) + " between two list builds: farther than the next block");
  };
  std::vector<double> record(static_cast<std::size_t>(width));
  std::size_t kept = 0;
  for (std::int32_t row : keep) {
    const int b = block_along(d, store.position[static_cast<std::size_t>(d * store.count + row)]);
    if (b == mine) {
      keep[kept++] = row;
      continue;
    }
    pack_record(fields, store, row, record.data());
    auto* to = destination(b, store.id[static_cast<std::size_t>(row)]);
    to->insert(to->end(), record.begin(), record.end());
    ++traffic_.migrated;
  }
  keep.resize(kept);
  std::vector<double> still;
  for (std::size_t r = 0; r < arrived.size(); r += static_cast<std::size_t>(width)) {
    const double* rec = arrived.data() + r;
    const int b = block_along(d, rec[d]);
    auto* to = b == mine ? &still : destination(b, std::bit_cast<std::int64_t>(rec[fields.id_offset()]));
    to->insert(to->end(), rec, rec + width);
    if (b != mine) ++traffic_.migrated;
  }
  swap(links, send, recv, false, 100 + 4 * d);
  arrived = std::move(still);
  for (const auto& r : recv) arrived.insert(arrived.end(), r.begin(), r.end());
}

void RankExchange::redistribute(ParticleStore& store, const PermuteSkip& dead) {
  const double start = omp_get_wtime();
  const ExchangeFields fields = fields_of(store);
  const int width = fields.width();
  const index_t n_old = store.count;
  // The rank's own rows, centres folded into the box (as one rank does); most stay.
  std::vector<std::int32_t> keep;
  keep.reserve(static_cast<std::size_t>(n_old));
  for (index_t i = 0; i < n_old; ++i) {
    if (!store.ghost.empty() && store.ghost[static_cast<std::size_t>(i)]) continue;
    for (int d = 0; d < 3; ++d) {
      double& x = store.position[static_cast<std::size_t>(d * n_old + i)];
      if (box_.periodic[d] && !(x >= box_.lo[d] && x < box_.hi(d))) x = wrap_periodic(x, box_.lo[d], box_.length[d]);
    }
    keep.push_back(static_cast<std::int32_t>(i));
  }
  std::vector<double> arrived;  // full records
  for (int d = 0; d < 3; ++d)
    if (decomposition_.blocks[d] > 1) migrate(store, fields, keep, arrived, d);
  const auto kept = static_cast<index_t>(keep.size());
  const index_t owned = kept + static_cast<index_t>(arrived.size() / static_cast<std::size_t>(width));

  // Ghosts, direction by direction. Rows: [0, kept) the kept rows, then the arrived records,
  // then the ghosts received so far (border records).
  std::vector<double> ghosts;
  const std::size_t scalars = 3 * fields.vectors.size(), id_at = static_cast<std::size_t>(fields.id_offset());
  auto position_of = [&](index_t row, int d) {
    if (row < kept) return store.position[static_cast<std::size_t>(d * n_old + keep[static_cast<std::size_t>(row)])];
    if (row < owned) return arrived[static_cast<std::size_t>((row - kept) * width + d)];
    return ghosts[static_cast<std::size_t>((row - owned) * border_width + d)];
  };
  auto append_border = [&](index_t row, std::vector<double>& out) {
    if (row < kept) {
      const auto i = static_cast<std::size_t>(keep[static_cast<std::size_t>(row)]);
      const auto n = static_cast<std::size_t>(n_old);
      out.insert(out.end(), {store.position[i], store.position[n + i], store.position[2 * n + i], store.radius[i],
                             store.inverse_mass[i], std::bit_cast<double>(store.id[i]),
                             store.keyed ? std::bit_cast<double>(store.order_key[i]) : 0.0});
    } else if (row < owned) {
      const double* r = arrived.data() + (row - kept) * width;  // radius, inverse mass, id, key follow the vectors
      out.insert(out.end(), {r[0], r[1], r[2], r[scalars], r[scalars + 1], r[id_at], fields.keyed ? r[id_at + 1] : 0.0});
    } else {
      const double* g = ghosts.data() + (row - owned) * border_width;
      out.insert(out.end(), g, g + border_width);
    }
  };
  for (int d = 0; d < 3; ++d) {
    links_[d].clear();
    if (decomposition_.blocks[d] == 1) continue;
    std::vector<Link> links = neighbours_along(d);
    std::vector<std::vector<double>> send(links.size()), recv(links.size());
    const index_t present = owned + static_cast<index_t>(ghosts.size() / border_width);
    for (std::size_t k = 0; k < links.size(); ++k)
      for (index_t row = 0; row < present; ++row) {
        if (!within_reach(d, links[k].block, position_of(row, d))) continue;
        links[k].send.push_back(static_cast<std::int32_t>(row));
        append_border(row, send[k]);
      }
    swap(links, send, recv, false, 200 + 4 * d);
    for (std::size_t k = 0; k < links.size(); ++k) {
      const auto first = owned + static_cast<index_t>(ghosts.size() / border_width);
      const auto count = static_cast<index_t>(recv[k].size() / border_width);
      for (index_t g = 0; g < count; ++g) links[k].recv.push_back(static_cast<std::int32_t>(first + g));
      ghosts.insert(ghosts.end(), recv[k].begin(), recv[k].end());
    }
    links_[d] = std::move(links);
  }
  const auto ghost_count = static_cast<index_t>(ghosts.size() / border_width);
  traffic_.ghosts += ghost_count;
  store = assemble(store, fields, keep, arrived, ghosts, owned + ghost_count, dead);
  traffic_.seconds += omp_get_wtime() - start;
}

// The new store: the kept rows (gathered array by array), the arrived records, then the ghosts
// (the caller sorts them into canonical order).
ParticleStore RankExchange::assemble(const ParticleStore& old, const ExchangeFields& fields, const std::vector<std::int32_t>& keep,
                                     const std::vector<double>& arrived, const std::vector<double>& ghosts, index_t n,
                                     const PermuteSkip& dead) {
  ParticleStore next;
  next.keep_layout_of(old);
  next.resize(n);
  const ExchangeFields to = fields_of(next);
  const auto kept = static_cast<index_t>(keep.size());
  const std::int32_t* from = keep.data();
  const index_t m = old.count;
  auto is_dead = [&](const std::vector<double>* v) {
    return (dead.velocity_dead && v == &old.velocity) || (dead.force_dead_or_zero && v == &old.force) ||
           (dead.stages_dead && (v == &old.position_stage || v == &old.velocity_stage));
  };
  for (std::size_t f = 0; f < fields.vectors.size(); ++f)
    for (int c = 0; c < 3 && !is_dead(fields.vectors[f]); ++c) {
      const double* src = fields.vectors[f]->data() + c * m;
      double* dst = to.vectors[f]->data() + c * n;
      for_each(kept, [=](index_t r) { dst[r] = src[from[r]]; });
    }
  for (std::size_t f = 0; f < fields.scalars.size(); ++f) {
    const double* src = fields.scalars[f]->data();
    double* dst = to.scalars[f]->data();
    for_each(kept, [=](index_t r) { dst[r] = src[from[r]]; });
  }
  for (std::size_t f = 0; f < fields.wides.size(); ++f)
    for (int c = 0; c < fields.wide_components; ++c) {
      const double* src = fields.wides[f]->data() + c * m;
      double* dst = to.wides[f]->data() + c * n;
      for_each(kept, [=](index_t r) { dst[r] = src[from[r]]; });
    }
  for (std::size_t f = 0; f < fields.bytes.size(); ++f)
    for (index_t r = 0; r < kept; ++r) (*to.bytes[f])[static_cast<std::size_t>(r)] = (*fields.bytes[f])[static_cast<std::size_t>(from[r])];
  for (index_t r = 0; r < kept; ++r) {
    next.id[static_cast<std::size_t>(r)] = old.id[static_cast<std::size_t>(from[r])];
    if (next.keyed) next.order_key[static_cast<std::size_t>(r)] = old.order_key[static_cast<std::size_t>(from[r])];
  }
  const int width = fields.width();
  const index_t owned = kept + static_cast<index_t>(arrived.size() / static_cast<std::size_t>(width));
  for (index_t i = kept; i < owned; ++i) unpack_record(to, next, i, arrived.data() + (i - kept) * width);
  for (index_t i = owned; i < n; ++i) {
    const double* r = ghosts.data() + (i - owned) * border_width;
    for (int c = 0; c < 3; ++c) next.position[static_cast<std::size_t>(c * n + i)] = r[c];
    next.radius[static_cast<std::size_t>(i)] = r[3];
    next.inverse_mass[static_cast<std::size_t>(i)] = r[4];
    next.id[static_cast<std::size_t>(i)] = std::bit_cast<std::int64_t>(r[5]);
    if (next.keyed) next.order_key[static_cast<std::size_t>(i)] = std::bit_cast<std::int64_t>(r[6]);
  }
  next.ghost.assign(static_cast<std::size_t>(n), 0);
  std::fill(next.ghost.begin() + owned, next.ghost.end(), 1);
  return next;
}

// Along each cut direction in turn, each neighbour gets the springs of the pairs one of whose
// particles it holds as a ghost (its rows of the last build's plan); springs that arrived along
// an earlier direction go on with the ghosts they came for, so corners take two hops as the
// ghosts do. A spring is 8 doubles: the two ids (their bits), xi, roll.
void RankExchange::share_springs(const ParticleStore& store, ContactHistory& history) {
  const double start = omp_get_wtime();
  constexpr int spring_width = 8;
  for (int d = 0; d < 3; ++d) {
    auto& links = links_[d];
    if (links.empty()) continue;
    std::vector<std::vector<double>> send(links.size()), recv(links.size());
    const std::vector<PairSpring>& springs = history.remembered();
    for (std::size_t k = 0; k < links.size(); ++k) {
      std::vector<std::int64_t> ids;
      ids.reserve(links[k].send.size());
      for (std::int32_t row : links[k].send) ids.push_back(store.id[static_cast<std::size_t>(row)]);
      std::sort(ids.begin(), ids.end());
      for (const PairSpring& p : springs) {
        if (!std::binary_search(ids.begin(), ids.end(), p.low_id) && !std::binary_search(ids.begin(), ids.end(), p.high_id))
          continue;
        send[k].insert(send[k].end(), {std::bit_cast<double>(p.low_id), std::bit_cast<double>(p.high_id), p.xi[0],
                                       p.xi[1], p.xi[2], p.roll[0], p.roll[1], p.roll[2]});
      }
    }
    swap(links, send, recv, false, 400 + 4 * d);
    std::vector<PairSpring> arrived;
    for (const auto& r : recv)
      for (std::size_t q = 0; q + spring_width <= r.size(); q += spring_width)
        arrived.push_back({std::bit_cast<std::int64_t>(r[q]), std::bit_cast<std::int64_t>(r[q + 1]),
                           {r[q + 2], r[q + 3], r[q + 4]}, {r[q + 5], r[q + 6], r[q + 7]}});
    history.merge(arrived);
  }
  traffic_.seconds += omp_get_wtime() - start;
}

void RankExchange::permuted(const std::vector<std::int32_t>& order) {
  std::vector<std::int32_t> new_row(order.size());
  for (std::size_t r = 0; r < order.size(); ++r) new_row[static_cast<std::size_t>(order[r])] = static_cast<std::int32_t>(r);
  // Both sides hold the particles of a link in the common storage order, so the sender's rows
  // and the receiver's, each sorted, still pair off one to one, and the refreshes then read
  // and write them in ascending order.
  for (auto& links : links_)
    for (auto& link : links) {
      for (auto& row : link.send) row = new_row[static_cast<std::size_t>(row)];
      for (auto& row : link.recv) row = new_row[static_cast<std::size_t>(row)];
      std::sort(link.send.begin(), link.send.end());
      std::sort(link.recv.begin(), link.recv.end());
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
    // array by array and component by component, rows ascending
    for (std::size_t k = 0; k < links.size(); ++k) {
      send[k].resize(links[k].send.size() * per_row);
      double* out = send[k].data();
      for (const auto* a : arrays)
        for (int c = 0; c < 3; ++c) {
          const double* column = a->data() + c * n;
          for (std::int32_t row : links[k].send) *out++ = column[row];
        }
      recv[k].resize(links[k].recv.size() * per_row);
    }
    swap(links, send, recv, true, 300 + 4 * d);
    for (std::size_t k = 0; k < links.size(); ++k) {
      const double* in = recv[k].data();
      for (auto* a : arrays)
        for (int c = 0; c < 3; ++c) {
          double* column = a->data() + c * n;
          for (std::int32_t row : links[k].recv) column[row] = *in++;
        }
      traffic_.refreshed_values += static_cast<std::int64_t>(recv[k].size());
    }
  }
  traffic_.seconds += omp_get_wtime() - start;
}

void RankExchange::max_all(double* values, int n) const {
  const double start = omp_get_wtime();
  MPI_Allreduce(MPI_IN_PLACE, values, n, MPI_DOUBLE, MPI_MAX, comm_);
  traffic_.reduction_seconds += omp_get_wtime() - start;
}

void RankExchange::sum_all(double* values, int n) const {
  const double start = omp_get_wtime();
  MPI_Allreduce(MPI_IN_PLACE, values, n, MPI_DOUBLE, MPI_SUM, comm_);
  traffic_.reduction_seconds += omp_get_wtime() - start;
}

}  // namespace fluidbed
#endif
