// Direct pressure solver for boxes periodic in the lateral directions (1, 2): a real-to-complex
// FFT of every x-plane diagonalises the lateral part of the discrete Laplacian (eigenvalues
// (2 - 2 cos(2 pi k / n)) / h^2, the exact eigenvalues of the 3-point stencil, so the result is
// the solution of the same discrete system as the multigrid solves), then one tridiagonal
// system along x per lateral mode (Thomas algorithm, factors precomputed), then the inverse FFT.
// Along x each end is Neumann or Dirichlet. FFTW3 does the transforms; the planes are transformed
// in parallel through the same dispatcher as every kernel (new-array execute is thread safe).
#pragma once
#include <complex>
#include <mutex>
#include <vector>

#include "poisson/poisson.hpp"

namespace fluidbed {

// FFTW's planner is not thread safe: every plan is made and destroyed under this lock.
std::mutex& fftw_planner_mutex();

// The Thomas factors of the x systems of the lateral modes [first, first + count) of an r2c
// transform with `modes` modes per x-plane, stored [i * count + (m - first)]; the singular
// problem's mode 0 is pinned (x_0 = 0).
void fft_x_factors(const PoissonSpec& spec, index_t modes, index_t first, index_t count, std::vector<double>& c_prime,
                   std::vector<double>& inv_denominator, std::vector<unsigned char>& pinned);
// The sweeps of those systems over `count` modes stored [i * count + m]; sub = -1 / h_x^2.
void fft_x_sweep(std::complex<double>* spectral, index_t nx, index_t count, const double* cp, const double* inv,
                 const unsigned char* pinned, double sub);

class FftPoisson : public PoissonSolver {
 public:
  // measure_plans = false (default) uses FFTW_ESTIMATE: the plan, hence the round-off, does not
  // depend on timings taken on a possibly busy machine, so runs are bitwise reproducible;
  // FFTW_MEASURE was measured 10-20 % faster on an idle core but picked very slow plans when
  // the machine was shared.
  explicit FftPoisson(const PoissonSpec& spec, bool measure_plans = false);
  ~FftPoisson() override;
  FftPoisson(const FftPoisson&) = delete;
  FftPoisson& operator=(const FftPoisson&) = delete;
  SolveReport solve(const double* rhs, double* x) override;
  std::string name() const override { return "fft"; }
  bool check_residual = true;  // compute the true residual for the report (one operator apply)
  static bool supports(const PoissonSpec& spec);

 private:
  index_t nx_ = 1, plane_ = 1, modes_ = 1;
  double* real_ = nullptr;   // nx planes of ny * nz reals
  void* spectral_ = nullptr; // nx planes of modes_ complex values (fftw_complex)
  void* forward_ = nullptr;  // fftw_plan of one plane
  void* backward_ = nullptr;
  std::vector<double> c_prime_, inv_denominator_;  // [i * modes + m]
  std::vector<double> line_diag_, ghosted_;
  double end_lo_ = 0.0, end_hi_ = 0.0;  // residual check: -lap diagonal, x with zero ghosts
  std::vector<unsigned char> pinned_;              // mode whose row 0 is replaced by x_0 = 0
};

}  // namespace fluidbed
