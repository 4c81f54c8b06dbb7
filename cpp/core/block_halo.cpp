#include "core/block_halo.hpp"
#include "core/communication_clock.hpp"

#ifdef FLUIDBED_WITH_MPI
namespace fluidbed {

BlockHalo::BlockHalo(const Decomposition& decomposition, int rank, MPI_Comm comm) : comm_(comm) {
  const auto c = decomposition.coordinates(rank);
  std::array<index_t, 3> cells{};
  for (int d = 0; d < 3; ++d) {
    cells[d] = decomposition.end_cell(d, c[d]) - decomposition.first_cell(d, c[d]);
    const int lo = decomposition.neighbor(rank, d, false), hi = decomposition.neighbor(rank, d, true);
    low_[d] = lo < 0 ? MPI_PROC_NULL : lo;
    high_[d] = hi < 0 ? MPI_PROC_NULL : hi;
  }
  layout_ = Layout::of(cells);
}

void BlockHalo::pack(const double* field, int d, index_t at, std::vector<double>& out) const {
  const int a = (d + 1) % 3, b = (d + 2) % 3;
  const Layout& L = layout_;
  out.resize(static_cast<std::size_t>(L.e[a] * L.e[b]));
  for (index_t p = 0; p < L.e[a]; ++p)
    for (index_t q = 0; q < L.e[b]; ++q)
      out[static_cast<std::size_t>(p * L.e[b] + q)] = field[(at + L.g[d]) * L.s[d] + p * L.s[a] + q * L.s[b]];
}

void BlockHalo::unpack(double* field, int d, index_t at, const std::vector<double>& in, bool add) const {
  const int a = (d + 1) % 3, b = (d + 2) % 3;
  const Layout& L = layout_;
  for (index_t p = 0; p < L.e[a]; ++p)
    for (index_t q = 0; q < L.e[b]; ++q) {
      double& slot = field[(at + L.g[d]) * L.s[d] + p * L.s[a] + q * L.s[b]];
      const double v = in[static_cast<std::size_t>(p * L.e[b] + q)];
      slot = add ? slot + v : v;
    }
}

// Send to `to` and receive from `from` (either may be MPI_PROC_NULL: then nothing arrives and
// the receive buffer is left empty). The tag tells the two directions of an axis apart.
void BlockHalo::exchange(int d, int to, int from, std::vector<double>& send, std::vector<double>& receive) const {
  receive.assign(send.size(), 0.0);
  const int tag = 2 * d + (to == high_[d] ? 1 : 0);
  MPI_Status status;
  {
    const CommunicationTimer timer;
    MPI_Sendrecv(send.data(), static_cast<int>(send.size()), MPI_DOUBLE, to, tag, receive.data(),
                 static_cast<int>(receive.size()), MPI_DOUBLE, from, tag, comm_, &status);
  }
  if (from == MPI_PROC_NULL) receive.clear();
}

void BlockHalo::fill_direction(double* field, int d) const {
  if (!layout_.active(d)) return;
  const index_t n = layout_.n[d];
  pack(field, d, n - 1, send_);  // my top layer becomes the upper neighbour's low ghost
  exchange(d, high_[d], low_[d], send_, receive_);
  if (!receive_.empty()) unpack(field, d, -1, receive_, false);
  pack(field, d, 0, send_);  // my bottom layer becomes the lower neighbour's high ghost
  exchange(d, low_[d], high_[d], send_, receive_);
  if (!receive_.empty()) unpack(field, d, n, receive_, false);
}

void BlockHalo::fill(double* field) const {
  for (int d = 0; d < 3; ++d) fill_direction(field, d);
}

void BlockHalo::fold_direction(double* field, int d) const {
  if (!layout_.active(d)) return;
  const index_t n = layout_.n[d];
  const std::vector<double> zero(static_cast<std::size_t>(layout_.e[(d + 1) % 3] * layout_.e[(d + 2) % 3]), 0.0);
  pack(field, d, -1, send_);  // my low ghost belongs to the lower neighbour's top layer
  if (low_[d] != MPI_PROC_NULL) unpack(field, d, -1, zero, false);
  exchange(d, low_[d], high_[d], send_, receive_);
  if (!receive_.empty()) unpack(field, d, n - 1, receive_, true);
  pack(field, d, n, send_);  // my high ghost belongs to the upper neighbour's bottom layer
  if (high_[d] != MPI_PROC_NULL) unpack(field, d, n, zero, false);
  exchange(d, high_[d], low_[d], send_, receive_);
  if (!receive_.empty()) unpack(field, d, 0, receive_, true);
}

void BlockHalo::fold(double* field) const {
  for (int d = 2; d >= 0; --d) fold_direction(field, d);
}

}  // namespace fluidbed
#endif
