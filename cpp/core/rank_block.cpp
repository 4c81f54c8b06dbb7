#include "core/rank_block.hpp"
#include "core/communication_clock.hpp"

#ifdef FLUIDBED_WITH_MPI
#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

namespace fluidbed {

RankBlock::RankBlock(const Decomposition& decomposition, int rank, MPI_Comm comm)
    : GridBlock(decomposition, rank), comm_(comm), halo_(decomposition, rank, comm) {
  int size = 0;
  MPI_Comm_size(comm, &size);
  if (size != decomposition.rank_count())
    throw std::invalid_argument("RankBlock: the communicator has " + std::to_string(size) +
                                " ranks, the decomposition " + std::to_string(decomposition.rank_count()));
  const auto c = decomposition.coordinates(rank);
  for (int d = 0; d < 3; ++d) {
    if (!cut(d)) continue;
    auto row = c;
    row[d] = 0;  // members of a row share every other coordinate
    MPI_Comm_split(comm, decomposition.rank_at(row), c[d], &row_[d]);
  }
}

RankBlock::~RankBlock() {
  for (auto& row : row_)
    if (row != MPI_COMM_NULL) MPI_Comm_free(&row);
}

double RankBlock::sum_all(double local) const {
  double total = 0.0;
  {
    const CommunicationTimer timer;
    MPI_Allreduce(&local, &total, 1, MPI_DOUBLE, MPI_SUM, comm_);
  }
  return total;
}

double RankBlock::max_all(double local) const {
  double total = 0.0;
  {
    const CommunicationTimer timer;
    MPI_Allreduce(&local, &total, 1, MPI_DOUBLE, MPI_MAX, comm_);
  }
  return total;
}

namespace {

// Layers [first, first + layers) along d of a cell field of extent cells (k fastest), over the
// whole extent of the other two directions: copied out (and cleared) or added in.
struct Slab {
  std::array<index_t, 3> extent;
  int d;
  template <class Visit>
  void visit(index_t first, index_t layers, Visit&& visit) const {
    std::array<index_t, 3> from{0, 0, 0}, to = extent;
    from[d] = first;
    to[d] = first + layers;
    std::size_t m = 0;
    for (index_t i = from[0]; i < to[0]; ++i)
      for (index_t j = from[1]; j < to[1]; ++j)
        for (index_t k = from[2]; k < to[2]; ++k) visit((i * extent[1] + j) * extent[2] + k, m++);
  }
};

}  // namespace

void RankBlock::fold_margins(double* field, const std::array<index_t, 3>& extent,
                             const std::array<index_t, 3>& margin_lo, const std::array<index_t, 3>& margin_hi) const {
  std::vector<double> send, receive;
  for (int d = 2; d >= 0; --d) {
    if (!cut(d)) continue;
    const index_t width = std::max(margin_lo[d], margin_hi[d]);  // alike on every side facing a rank
    const index_t inner = extent[d] - margin_lo[d] - margin_hi[d];
    const Slab slab{extent, d};
    const std::size_t size = static_cast<std::size_t>(width * extent[0] * extent[1] * extent[2] / extent[d]);
    auto pass = [&](bool high) {
      // my margin on one side goes to the rank across it; the rank across the other side sends
      // me its margin facing me, which lands on my edge layers next to that side
      const index_t out_width = high ? margin_hi[d] : margin_lo[d];
      const index_t in_width = high ? margin_lo[d] : margin_hi[d];
      const int to = out_width > 0 ? decomposition().neighbor(rank(), d, high) : MPI_PROC_NULL;
      const int from = in_width > 0 ? decomposition().neighbor(rank(), d, !high) : MPI_PROC_NULL;
      send.assign(out_width > 0 ? size : 0, 0.0);
      if (out_width > 0)
        slab.visit(high ? margin_lo[d] + inner : 0, width, [&](index_t q, std::size_t m) {
          send[m] = field[q];
          field[q] = 0.0;
        });
      receive.assign(in_width > 0 ? size : 0, 0.0);
      MPI_Status status;
      {
        const CommunicationTimer timer;
        MPI_Sendrecv(send.data(), static_cast<int>(send.size()), MPI_DOUBLE, to, 100 + 2 * d + high, receive.data(),
                     static_cast<int>(receive.size()), MPI_DOUBLE, from, 100 + 2 * d + high, comm_, &status);
      }
      if (in_width > 0)
        slab.visit(high ? margin_lo[d] : margin_lo[d] + inner - width, width,
                   [&](index_t q, std::size_t m) { field[q] += receive[m]; });
    };
    pass(false);
    pass(true);
  }
}

RankBlock::LinePlan RankBlock::plan(int d, const std::array<index_t, 3>& count) const {
  if (!cut(d))
    throw std::logic_error("RankBlock: lines along direction " + std::to_string(d) + " are not cut");
  LinePlan p;
  MPI_Comm_size(row_[d], &p.members);
  MPI_Comm_rank(row_[d], &p.me);
  const int a = (d + 1) % 3, b = (d + 2) % 3;
  p.lines = count[a] * count[b];
  // Segment lengths differ where a block's first face is a boundary face (not solved).
  long long mine = static_cast<long long>(count[d]);
  std::vector<long long> all(static_cast<std::size_t>(p.members));
  {
    const CommunicationTimer timer;
    MPI_Allgather(&mine, 1, MPI_LONG_LONG, all.data(), 1, MPI_LONG_LONG, row_[d]);
  }
  p.segment.assign(all.begin(), all.end());
  const index_t my_lines = p.first_line(p.me + 1) - p.first_line(p.me);
  p.send_counts.resize(p.members);
  p.send_offsets.resize(p.members);
  p.receive_counts.resize(p.members);
  p.receive_offsets.resize(p.members);
  int sent = 0, received = 0;
  for (int m = 0; m < p.members; ++m) {
    p.send_counts[m] = static_cast<int>((p.first_line(m + 1) - p.first_line(m)) * count[d]);
    p.receive_counts[m] = static_cast<int>(my_lines * p.segment[m]);
    p.send_offsets[m] = sent;
    p.receive_offsets[m] = received;
    sent += p.send_counts[m];
    received += p.receive_counts[m];
  }
  return p;
}

namespace {

// Storage index of point i along d of line l through the box.
struct LineIndex {
  Layout L;
  int d, a, b;
  std::array<index_t, 3> begin, count;
  index_t at(index_t l, index_t i) const {
    std::array<index_t, 3> x{};
    x[a] = begin[a] + l / count[b];
    x[b] = begin[b] + l % count[b];
    x[d] = begin[d] + i;
    return L.at(x[0], x[1], x[2]);
  }
};

}  // namespace

void RankBlock::gather_lines(const double* field, int d, const std::array<index_t, 3>& begin,
                             const std::array<index_t, 3>& count, LineShare& share) const {
  const LinePlan p = plan(d, count);
  const LineIndex at{layout(), d, (d + 1) % 3, (d + 2) % 3, begin, count};
  const index_t n = count[d];
  std::vector<double>& send = share.scratch;
  send.resize(static_cast<std::size_t>(p.lines * n));
  for (index_t l = 0; l < p.lines; ++l)  // line-major: member m's lines are contiguous
    for (index_t i = 0; i < n; ++i) send[static_cast<std::size_t>(l * n + i)] = field[at.at(l, i)];
  share.lines = p.first_line(p.me + 1) - p.first_line(p.me);
  share.length = 0;
  for (index_t s : p.segment) share.length += s;
  std::vector<double> received(static_cast<std::size_t>(share.lines * share.length));
  {
    const CommunicationTimer timer;
    MPI_Alltoallv(send.data(), p.send_counts.data(), p.send_offsets.data(), MPI_DOUBLE, received.data(),
                  p.receive_counts.data(), p.receive_offsets.data(), MPI_DOUBLE, row_[d]);
  }
  // From [member][line][segment] to [line][member's segment]
  share.values.resize(received.size());
  index_t along = 0;
  for (int m = 0; m < p.members; ++m) {
    const double* from = received.data() + p.receive_offsets[m];
    for (index_t l = 0; l < share.lines; ++l)
      for (index_t i = 0; i < p.segment[m]; ++i)
        share.values[static_cast<std::size_t>(l * share.length + along + i)] = from[l * p.segment[m] + i];
    along += p.segment[m];
  }
}

void RankBlock::scatter_lines(double* field, int d, const std::array<index_t, 3>& begin,
                              const std::array<index_t, 3>& count, LineShare& share) const {
  const LinePlan p = plan(d, count);
  std::vector<double> back(share.values.size());
  index_t along = 0;
  for (int m = 0; m < p.members; ++m) {
    double* to = back.data() + p.receive_offsets[m];
    for (index_t l = 0; l < share.lines; ++l)
      for (index_t i = 0; i < p.segment[m]; ++i)
        to[l * p.segment[m] + i] = share.values[static_cast<std::size_t>(l * share.length + along + i)];
    along += p.segment[m];
  }
  const index_t n = count[d];
  std::vector<double>& mine = share.scratch;
  mine.resize(static_cast<std::size_t>(p.lines * n));
  {
    const CommunicationTimer timer;
    MPI_Alltoallv(back.data(), p.receive_counts.data(), p.receive_offsets.data(), MPI_DOUBLE, mine.data(),
                  p.send_counts.data(), p.send_offsets.data(), MPI_DOUBLE, row_[d]);
  }
  const LineIndex at{layout(), d, (d + 1) % 3, (d + 2) % 3, begin, count};
  for (index_t l = 0; l < p.lines; ++l)
    for (index_t i = 0; i < n; ++i) field[at.at(l, i)] = mine[static_cast<std::size_t>(l * n + i)];
}

}  // namespace fluidbed
#endif
