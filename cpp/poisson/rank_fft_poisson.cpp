#include "poisson/rank_fft_poisson.hpp"
#include "core/communication_clock.hpp"

#ifdef FLUIDBED_WITH_MPI
#include <fftw3.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "core/halo.hpp"

namespace fluidbed {

bool RankFftPoisson::supports(const PoissonSpec& spec, const Decomposition& decomposition) {
  if (!FftPoisson::supports(spec) || decomposition.blocks[0] != 1) return false;
  const index_t ny = spec.cells[1], nz = spec.cells[2];
  const index_t modes = nz > 1 ? ny * (nz / 2 + 1) : (ny > 1 ? ny / 2 + 1 : 1);
  const index_t ranks = decomposition.rank_count();
  return spec.cells[0] >= ranks && modes >= ranks;
}

RankFftPoisson::RankFftPoisson(const PoissonSpec& spec, const Decomposition& decomposition, int rank, MPI_Comm comm)
    : decomposition_(decomposition), rank_(rank), ranks_(decomposition.rank_count()), comm_(comm),
      halo_(decomposition, rank, comm) {
  spec.validate();
  if (!supports(spec, decomposition))
    throw std::invalid_argument(
        "the FFT pressure solve across ranks needs periodic lateral directions, a split of them only (not of x), "
        "and at least as many x-planes and lateral modes as ranks");
  spec_ = spec;
  nx_ = spec.cells[0];
  ny_ = spec.cells[1];
  nz_ = spec.cells[2];
  plane_ = ny_ * nz_;
  int dimension = 0;
  int dims[2] = {1, 1};
  if (ny_ > 1) dims[dimension++] = static_cast<int>(ny_);
  if (nz_ > 1) dims[dimension++] = static_cast<int>(nz_);
  modes_ = dimension == 0 ? 1 : plane_ / dims[dimension - 1] * (dims[dimension - 1] / 2 + 1);
  layout_ = halo_.layout();
  const Range xs = x_slab(rank_), ms = mode_slab(rank_);
  slab_real_.assign(static_cast<std::size_t>((xs[1] - xs[0]) * plane_), 0.0);
  slab_spectral_.assign(static_cast<std::size_t>((xs[1] - xs[0]) * modes_), 0.0);
  mode_columns_.assign(static_cast<std::size_t>(nx_ * (ms[1] - ms[0])), 0.0);
  fft_x_factors(spec, modes_, ms[0], ms[1] - ms[0], c_prime_, inv_denominator_, pinned_);
  if (dimension > 0) {
    std::lock_guard<std::mutex> lock(fftw_planner_mutex());
    const unsigned flags = FFTW_ESTIMATE | FFTW_UNALIGNED;  // the plan of FftPoisson: the same round-off
    std::vector<double> real(static_cast<std::size_t>(plane_));
    std::vector<std::complex<double>> spectral(static_cast<std::size_t>(modes_));
    auto* c = reinterpret_cast<fftw_complex*>(spectral.data());
    forward_ = fftw_plan_dft_r2c(dimension, dims, real.data(), c, flags);
    backward_ = fftw_plan_dft_c2r(dimension, dims, c, real.data(), flags | FFTW_DESTROY_INPUT);
    if (!forward_ || !backward_) throw std::runtime_error("FFTW planning failed");
  }
  ghosted_.assign(static_cast<std::size_t>(layout_.size), 0.0);
  for (auto* v : {&send_counts_, &send_offsets_, &receive_counts_, &receive_offsets_}) v->assign(ranks_, 0);
}

RankFftPoisson::~RankFftPoisson() {
  std::lock_guard<std::mutex> lock(fftw_planner_mutex());
  if (forward_) fftw_destroy_plan(static_cast<fftw_plan>(forward_));
  if (backward_) fftw_destroy_plan(static_cast<fftw_plan>(backward_));
}

RankFftPoisson::Range RankFftPoisson::cells(int r, int d) const {
  const int b = decomposition_.coordinates(r)[d];
  return {decomposition_.first_cell(d, b), decomposition_.end_cell(d, b)};
}

namespace {
void offsets(const std::vector<int>& counts, std::vector<int>& out) {
  int at = 0;
  for (std::size_t r = 0; r < counts.size(); ++r) {
    out[r] = at;
    at += counts[r];
  }
}
}  // namespace

// My block's cells of every x-plane go to the rank holding that plane.
void RankFftPoisson::blocks_to_slabs(const double* rhs, double mean, double scale) {
  const Range y = cells(rank_, 1), z = cells(rank_, 2);
  const index_t lateral = (y[1] - y[0]) * (z[1] - z[0]);
  send_.clear();
  for (int s = 0; s < ranks_; ++s) {
    const Range xs = x_slab(s);
    send_counts_[s] = static_cast<int>((xs[1] - xs[0]) * lateral);
    for (index_t i = xs[0]; i < xs[1]; ++i)
      for (index_t j = 0; j < y[1] - y[0]; ++j)
        for (index_t k = 0; k < z[1] - z[0]; ++k) send_.push_back(scale * (rhs[layout_.at(i, j, k)] - mean));
  }
  const Range mine = x_slab(rank_);
  for (int r = 0; r < ranks_; ++r)
    receive_counts_[r] = static_cast<int>((mine[1] - mine[0]) * (cells(r, 1)[1] - cells(r, 1)[0]) *
                                          (cells(r, 2)[1] - cells(r, 2)[0]));
  offsets(send_counts_, send_offsets_);
  offsets(receive_counts_, receive_offsets_);
  receive_.resize(static_cast<std::size_t>(receive_offsets_[ranks_ - 1] + receive_counts_[ranks_ - 1]));
  {
    const CommunicationTimer timer;
    MPI_Alltoallv(send_.data(), send_counts_.data(), send_offsets_.data(), MPI_DOUBLE, receive_.data(),
                  receive_counts_.data(), receive_offsets_.data(), MPI_DOUBLE, comm_);
  }
  for (int r = 0; r < ranks_; ++r) {
    const Range ry = cells(r, 1), rz = cells(r, 2);
    const double* from = receive_.data() + receive_offsets_[r];
    for (index_t i = mine[0]; i < mine[1]; ++i)
      for (index_t j = ry[0]; j < ry[1]; ++j)
        for (index_t k = rz[0]; k < rz[1]; ++k) slab_real_[static_cast<std::size_t>((i - mine[0]) * plane_ + j * nz_ + k)] = *from++;
  }
}

// The inverse of blocks_to_slabs: my planes' values back to the blocks that hold them.
void RankFftPoisson::slabs_to_blocks(double* x) {
  const Range mine = x_slab(rank_);
  send_.clear();
  for (int r = 0; r < ranks_; ++r) {
    const Range ry = cells(r, 1), rz = cells(r, 2);
    for (index_t i = mine[0]; i < mine[1]; ++i)
      for (index_t j = ry[0]; j < ry[1]; ++j)
        for (index_t k = rz[0]; k < rz[1]; ++k)
          send_.push_back(slab_real_[static_cast<std::size_t>((i - mine[0]) * plane_ + j * nz_ + k)]);
  }
  // the counts of blocks_to_slabs, the other way
  receive_.resize(static_cast<std::size_t>(send_offsets_[ranks_ - 1] + send_counts_[ranks_ - 1]));
  {
    const CommunicationTimer timer;
    MPI_Alltoallv(send_.data(), receive_counts_.data(), receive_offsets_.data(), MPI_DOUBLE, receive_.data(),
                  send_counts_.data(), send_offsets_.data(), MPI_DOUBLE, comm_);
  }
  const Range y = cells(rank_, 1), z = cells(rank_, 2);
  const double* from = receive_.data();
  for (int s = 0; s < ranks_; ++s) {
    const Range xs = x_slab(s);
    for (index_t i = xs[0]; i < xs[1]; ++i)
      for (index_t j = 0; j < y[1] - y[0]; ++j)
        for (index_t k = 0; k < z[1] - z[0]; ++k) x[layout_.at(i, j, k)] = *from++;
  }
}

namespace {

// One all-to-all of complex entries (i, m): to each rank r the entries of its box sent(r),
// read through out(i, m); from each rank r the entries of its box received(r), written through
// in(i, m). A box is {x range, mode range}, walked x-major on both sides.
template <class Sent, class Out, class Received, class In>
void transpose_spectra(int ranks, MPI_Comm comm, std::vector<double>& send, std::vector<double>& receive,
                       Sent sent, Out out, Received received, In in) {
  std::vector<int> sc(ranks), so(ranks), rc(ranks), ro(ranks);
  send.clear();
  for (int r = 0; r < ranks; ++r) {
    const auto [xs, ms] = sent(r);
    sc[r] = static_cast<int>(2 * (xs[1] - xs[0]) * (ms[1] - ms[0]));
    for (index_t i = xs[0]; i < xs[1]; ++i)
      for (index_t m = ms[0]; m < ms[1]; ++m) {
        const std::complex<double> v = out(i, m);
        send.push_back(v.real());
        send.push_back(v.imag());
      }
    const auto [xr, mr] = received(r);
    rc[r] = static_cast<int>(2 * (xr[1] - xr[0]) * (mr[1] - mr[0]));
  }
  offsets(sc, so);
  offsets(rc, ro);
  receive.resize(static_cast<std::size_t>(ro[ranks - 1] + rc[ranks - 1]));
  {
    const CommunicationTimer timer;
    MPI_Alltoallv(send.data(), sc.data(), so.data(), MPI_DOUBLE, receive.data(), rc.data(), ro.data(), MPI_DOUBLE,
                  comm);
  }
  const double* from = receive.data();
  for (int r = 0; r < ranks; ++r) {
    const auto [xr, mr] = received(r);
    for (index_t i = xr[0]; i < xr[1]; ++i)
      for (index_t m = mr[0]; m < mr[1]; ++m, from += 2) in(i, m) = {from[0], from[1]};
  }
}

}  // namespace

// My planes' spectra, mode slab by mode slab, to the ranks solving those modes along x.
void RankFftPoisson::planes_to_modes() {
  const Range mine = x_slab(rank_), my_modes = mode_slab(rank_);
  const index_t count = my_modes[1] - my_modes[0];
  transpose_spectra(
      ranks_, comm_, send_, receive_, [&](int r) { return std::array<Range, 2>{mine, mode_slab(r)}; },
      [&](index_t i, index_t m) { return slab_spectral_[static_cast<std::size_t>((i - mine[0]) * modes_ + m)]; },
      [&](int r) { return std::array<Range, 2>{x_slab(r), my_modes}; },
      [&](index_t i, index_t m) -> std::complex<double>& {
        return mode_columns_[static_cast<std::size_t>(i * count + m - my_modes[0])];
      });
}

// The inverse: my modes' columns back to the ranks holding their x-planes.
void RankFftPoisson::modes_to_planes() {
  const Range mine = x_slab(rank_), my_modes = mode_slab(rank_);
  const index_t count = my_modes[1] - my_modes[0];
  transpose_spectra(
      ranks_, comm_, send_, receive_, [&](int r) { return std::array<Range, 2>{x_slab(r), my_modes}; },
      [&](index_t i, index_t m) { return mode_columns_[static_cast<std::size_t>(i * count + m - my_modes[0])]; },
      [&](int r) { return std::array<Range, 2>{mine, mode_slab(r)}; },
      [&](index_t i, index_t m) -> std::complex<double>& {
        return slab_spectral_[static_cast<std::size_t>((i - mine[0]) * modes_ + m)];
      });
}

SolveReport RankFftPoisson::solve(const double* rhs, double* x) {
  const Layout L = layout_;
  const bool singular = spec_.singular();
  const double cells_total = static_cast<double>(nx_ * plane_);
  auto global_sum = [&](double v) {
    double total = 0.0;
    {
      const CommunicationTimer timer;
      MPI_Allreduce(&v, &total, 1, MPI_DOUBLE, MPI_SUM, comm_);
    }
    return total;
  };
  const double rhs_mean = singular ? global_sum(interior_sum_q(L, [=](index_t q) { return rhs[q]; })) / cells_total : 0.0;
  // -lap x = -rhs; the 1 / (ny nz) of the unnormalised transform pair is folded in here.
  blocks_to_slabs(rhs, rhs_mean, -1.0 / static_cast<double>(plane_));
  const Range mine = x_slab(rank_);
  const index_t planes = mine[1] - mine[0], plane = plane_, modes = modes_;
  double* real = slab_real_.data();
  std::complex<double>* spectral = slab_spectral_.data();
  auto* fwd = static_cast<fftw_plan>(forward_);
  auto* bwd = static_cast<fftw_plan>(backward_);
  if (fwd)
    for_each(planes, [=](index_t i) {
      fftw_execute_dft_r2c(fwd, real + i * plane, reinterpret_cast<fftw_complex*>(spectral + i * modes));
    });
  else
    for_each(planes, [=](index_t i) { spectral[i] = real[i]; });
  planes_to_modes();
  const Range my_modes = mode_slab(rank_);
  const double sub = nx_ > 1 ? -1.0 / (spec_.spacing[0] * spec_.spacing[0]) : 0.0;
  fft_x_sweep(mode_columns_.data(), nx_, my_modes[1] - my_modes[0], c_prime_.data(), inv_denominator_.data(),
              pinned_.data(), sub);
  modes_to_planes();
  if (bwd)
    for_each(planes, [=](index_t i) {
      fftw_execute_dft_c2r(bwd, reinterpret_cast<fftw_complex*>(spectral + i * modes), real + i * plane);
    });
  else
    for_each(planes, [=](index_t i) { real[i] = spectral[i].real(); });
  slabs_to_blocks(x);
  if (singular) {
    const double mean = global_sum(interior_sum_q(L, [=](index_t q) { return x[q]; })) / cells_total;
    for_each_interior(L, [=](index_t q) { x[q] -= mean; });
  }
  SolveReport report;
  report.iterations = 1;
  const double res = residual(rhs, rhs_mean, x, report.rhs_norm);
  report.relative_residual = report.rhs_norm > 0.0 ? res / report.rhs_norm : 0.0;
  return report;
}

// ||rhs - mean - lap(x)|| and ||rhs - mean|| over the whole grid: x's ghosts from the
// neighbours (BlockHalo) and from the x walls' conditions.
double RankFftPoisson::residual(const double* rhs, double mean, const double* x, double& rhs_norm) {
  const Layout L = layout_;
  double* g = ghosted_.data();
  interior_copy(L, x, g);
  halo_.fill(g);  // lateral neighbours, periodic images included; the x walls below
  const Halo lo = spec_.lo[0] == PoissonBC::dirichlet ? Halo::odd : Halo::even;
  const Halo hi = spec_.hi[0] == PoissonBC::dirichlet ? Halo::odd : Halo::even;
  fill_halo_direction(g, L, 0, lo, hi);
  std::array<double, 3> ih2{};
  for (int d = 0; d < 3; ++d) ih2[d] = L.active(d) ? 1.0 / (spec_.spacing[d] * spec_.spacing[d]) : 0.0;
  double sums[2] = {0.0, 0.0};
  sums[0] = interior_sum_q(L, [=](index_t q) {
    double lap = 0.0;
    for (int d = 0; d < 3; ++d)
      if (ih2[d] > 0.0) lap += (g[q + L.s[d]] - 2.0 * g[q] + g[q - L.s[d]]) * ih2[d];
    const double r = rhs[q] - mean - lap;
    return r * r;
  });
  sums[1] = interior_sum_q(L, [=](index_t q) { return (rhs[q] - mean) * (rhs[q] - mean); });
  double totals[2] = {0.0, 0.0};
  {
    const CommunicationTimer timer;
    MPI_Allreduce(sums, totals, 2, MPI_DOUBLE, MPI_SUM, comm_);
  }
  rhs_norm = std::sqrt(totals[1]);
  return std::sqrt(totals[0]);
}

}  // namespace fluidbed
#endif
