#include "poisson/fft_poisson.hpp"

#include <fftw3.h>

#include <cmath>
#include <complex>
#include <mutex>
#include <numbers>
#include <stdexcept>

namespace fluidbed {

std::mutex& fftw_planner_mutex() {
  static std::mutex m;
  return m;
}

// Lateral eigenvalues of -lap per mode, then the Thomas factors of the x systems of modes
// [first, first + count), stored [i * count + (m - first)].
void fft_x_factors(const PoissonSpec& spec, index_t modes, index_t first, index_t count, std::vector<double>& c_prime,
                   std::vector<double>& inv_denominator, std::vector<unsigned char>& pinned) {
  const index_t nx = spec.cells[0], ny = spec.cells[1], nz = spec.cells[2];
  std::vector<double> mu(static_cast<std::size_t>(modes), 0.0);
  const index_t nzc = nz > 1 ? nz / 2 + 1 : 1;
  const index_t nyc = (ny > 1 && nz == 1) ? ny / 2 + 1 : ny;
  const double two_pi = 2.0 * std::numbers::pi;
  for (index_t a = 0; a < nyc; ++a)
    for (index_t b = 0; b < nzc; ++b) {
      double m = 0.0;
      if (ny > 1) m += (2.0 - 2.0 * std::cos(two_pi * a / ny)) / (spec.spacing[1] * spec.spacing[1]);
      if (nz > 1) m += (2.0 - 2.0 * std::cos(two_pi * b / nz)) / (spec.spacing[2] * spec.spacing[2]);
      mu[a * nzc + b] = m;
    }
  const double ih2 = nx > 1 ? 1.0 / (spec.spacing[0] * spec.spacing[0]) : 0.0;
  const double end_lo = spec.lo[0] == PoissonBC::dirichlet ? 3.0 : 1.0;
  const double end_hi = spec.hi[0] == PoissonBC::dirichlet ? 3.0 : 1.0;
  const bool singular = spec.singular();
  c_prime.assign(static_cast<std::size_t>(nx * count), 0.0);
  inv_denominator.assign(static_cast<std::size_t>(nx * count), 0.0);
  pinned.assign(static_cast<std::size_t>(count), 0);
  for (index_t m = first; m < first + count; ++m) {
    const index_t column = m - first;
    const bool pin = singular && m == 0;
    pinned[column] = pin ? 1 : 0;
    double c_prev = 0.0;
    for (index_t i = 0; i < nx; ++i) {
      double diag = mu[m] + 2.0 * ih2;
      if (i == 0) diag -= (2.0 - end_lo) * ih2;
      if (i == nx - 1) diag -= (2.0 - end_hi) * ih2;
      if (nx == 1) diag = mu[m] + (spec.lo[0] == PoissonBC::dirichlet ? 2.0 * ih2 : 0.0) +
                          (spec.hi[0] == PoissonBC::dirichlet ? 2.0 * ih2 : 0.0);
      double sub = i > 0 ? -ih2 : 0.0;
      double sup = i < nx - 1 ? -ih2 : 0.0;
      if (pin && i == 0) {
        diag = 1.0;
        sup = 0.0;
      }
      const double denom = diag - sub * c_prev;
      inv_denominator[i * count + column] = 1.0 / denom;
      c_prime[i * count + column] = sup / denom;
      c_prev = sup / denom;
    }
  }
}

// The Thomas sweeps along x of `count` modes stored [i * count + m], in blocks of modes so that
// the x walk touches contiguous memory.
void fft_x_sweep(std::complex<double>* spectral, index_t nx, index_t count, const double* cp, const double* inv,
                 const unsigned char* pinned, double sub) {
  constexpr index_t block = 16;
  for_each_run((count + block - 1) / block, nx * block, [=](index_t blk) {
    const index_t m0 = blk * block, m1 = m0 + block < count ? m0 + block : count;
    for (index_t m = m0; m < m1; ++m) {
      if (pinned[m]) spectral[m] = 0.0;
      spectral[m] *= inv[m];
    }
    for (index_t i = 1; i < nx; ++i)
      for (index_t m = m0; m < m1; ++m) {
        const index_t q = i * count + m;
        spectral[q] = (spectral[q] - sub * spectral[q - count]) * inv[q];
      }
    for (index_t i = nx - 2; i >= 0; --i)
      for (index_t m = m0; m < m1; ++m) {
        const index_t q = i * count + m;
        spectral[q] -= cp[q] * spectral[q + count];
      }
  });
}

bool FftPoisson::supports(const PoissonSpec& s) {
  for (int d = 1; d < 3; ++d)
    if (s.cells[d] > 1 && s.lo[d] != PoissonBC::periodic) return false;
  return s.lo[0] != PoissonBC::periodic || s.cells[0] == 1;
}

FftPoisson::FftPoisson(const PoissonSpec& spec, bool measure_plans) {
  spec.validate();
  if (!supports(spec))
    throw std::invalid_argument(
        "fft Poisson solver needs periodic lateral directions (1, 2) and a Neumann or Dirichlet "
        "x direction; use the multigrid solver otherwise");
  spec_ = spec;
  const index_t ny = spec.cells[1], nz = spec.cells[2];
  nx_ = spec.cells[0];
  plane_ = ny * nz;
  int rank = 0;
  int dims[2] = {1, 1};
  if (ny > 1) dims[rank++] = static_cast<int>(ny);
  if (nz > 1) dims[rank++] = static_cast<int>(nz);
  modes_ = rank == 0 ? 1 : plane_ / dims[rank - 1] * (dims[rank - 1] / 2 + 1);
  real_ = fftw_alloc_real(static_cast<std::size_t>(nx_ * plane_));
  spectral_ = fftw_alloc_complex(static_cast<std::size_t>(nx_ * modes_));
  if (rank > 0) {
    std::lock_guard<std::mutex> lock(fftw_planner_mutex());
    const unsigned flags = (measure_plans ? FFTW_MEASURE : FFTW_ESTIMATE) | FFTW_UNALIGNED;
    auto* c = static_cast<fftw_complex*>(spectral_);
    forward_ = fftw_plan_dft_r2c(rank, dims, real_, c, flags);
    backward_ = fftw_plan_dft_c2r(rank, dims, c, real_, flags | FFTW_DESTROY_INPUT);
    if (!forward_ || !backward_) throw std::runtime_error("FFTW planning failed");
  }

  fft_x_factors(spec, modes_, 0, modes_, c_prime_, inv_denominator_, pinned_);
  line_diag_ = build_line_diagonal(spec, end_lo_, end_hi_);
  ghosted_.assign(static_cast<std::size_t>(spec.layout().size), 0.0);
}

FftPoisson::~FftPoisson() {
  std::lock_guard<std::mutex> lock(fftw_planner_mutex());
  if (forward_) fftw_destroy_plan(static_cast<fftw_plan>(forward_));
  if (backward_) fftw_destroy_plan(static_cast<fftw_plan>(backward_));
  fftw_free(real_);
  fftw_free(spectral_);
}

SolveReport FftPoisson::solve(const double* rhs, double* x) {
  const Layout L = spec_.layout();
  const index_t nx = nx_, plane = plane_, modes = modes_;
  const bool singular = spec_.singular();
  double* real = real_;
  auto* spec_data = static_cast<std::complex<double>*>(spectral_);
  double rhs_mean = 0.0;
  if (singular)
    rhs_mean = interior_sum_q(L, [=](index_t q) { return rhs[q]; }) /
               static_cast<double>(L.interior_count());
  // -lap x = -rhs; the 1 / (ny nz) of the unnormalised transform pair is folded in here.
  const double scale = -1.0 / static_cast<double>(plane);
  const index_t len = line_length(L);
  for_each_run(line_count(L), len, [=](index_t line) {
    const index_t from = line_start(L, line), to = line * len;
    for (index_t m = 0; m < len; ++m) real[to + m] = scale * (rhs[from + m] - rhs_mean);
  });
  auto* fwd = static_cast<fftw_plan>(forward_);
  auto* bwd = static_cast<fftw_plan>(backward_);
  if (fwd) {
    for_each_run(nx, plane, [=](index_t i) {
      fftw_execute_dft_r2c(fwd, real + i * plane,
                           reinterpret_cast<fftw_complex*>(spec_data + i * modes));
    });
  } else {
    for_each(nx, [=](index_t i) { spec_data[i] = real[i]; });
  }
  const double sub = nx > 1 ? -1.0 / (spec_.spacing[0] * spec_.spacing[0]) : 0.0;
  fft_x_sweep(spec_data, nx, modes, c_prime_.data(), inv_denominator_.data(), pinned_.data(), sub);
  if (bwd) {
    for_each_run(nx, plane, [=](index_t i) {
      fftw_execute_dft_c2r(bwd, reinterpret_cast<fftw_complex*>(spec_data + i * modes),
                           real + i * plane);
    });
  } else {
    for_each(nx, [=](index_t i) { real[i] = spec_data[i].real(); });
  }
  for_each_run(line_count(L), len, [=](index_t line) {
    const index_t to = line_start(L, line), from = line * len;
    for (index_t m = 0; m < len; ++m) x[to + m] = real[from + m];
  });
  if (singular) remove_mean(L, x);
  SolveReport rep;
  rep.iterations = 1;
  if (check_residual && row_stencil_applies(spec_)) {
    const RowStencil S = make_row_stencil(spec_, line_diag_.data(), end_lo_, end_hi_);
    double* xs = ghosted_.data();
    interior_copy(L, x, xs);
    fill_halo(xs, L, spec_.periodic_halo());
    rep.rhs_norm = std::sqrt(row_sum(S, [=](index_t c) {
      const double v = rhs[c] - rhs_mean;
      return v * v;
    }));
    // S applies -lap: the residual of lap(x) = rhs is rhs + S x
    const double res = std::sqrt(row_sum_diag(S, [=](index_t c, double d) {
      const double v = rhs[c] - rhs_mean + (d * xs[c] - S.neighbours(xs, c));
      return v * v;
    }));
    rep.relative_residual = rep.rhs_norm > 0.0 ? res / rep.rhs_norm : 0.0;
  }
  fill_halo(x, L, spec_.periodic_halo());
  return rep;
}

}  // namespace fluidbed
