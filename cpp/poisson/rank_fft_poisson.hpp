// The direct (FFT) pressure solve of poisson/fft_poisson.hpp across MPI ranks, for grids cut in
// the lateral (periodic) directions only, as the fluidized-bed cases are by default. Each rank
// hands in its block (all of x, part of y and z); two transposes make it whole: the blocks are
// redistributed into slabs of x-planes, each rank transforms its planes (the same FFTW plan as
// one process), the spectra are redistributed into slabs of lateral modes for the tridiagonal
// x solves (the same factors), and the way back mirrors it. The solution is that of the same
// discrete system as FftPoisson's, direct (one "iteration"), to round-off; each solve moves the
// field four times through MPI_Alltoallv. Compiled only where CMake found MPI.
#pragma once
#ifdef FLUIDBED_WITH_MPI
#include <mpi.h>

#include <array>
#include <complex>
#include <vector>

#include "core/block_halo.hpp"
#include "core/decomposition.hpp"
#include "poisson/fft_poisson.hpp"

namespace fluidbed {

class RankFftPoisson : public PoissonSolver {
 public:
  // global_spec as FftPoisson::supports requires; decomposition not cut along x, with at least
  // as many x-planes and lateral modes as ranks (supports() says). Collective over comm.
  RankFftPoisson(const PoissonSpec& global_spec, const Decomposition& decomposition, int rank, MPI_Comm comm);
  ~RankFftPoisson() override;
  RankFftPoisson(const RankFftPoisson&) = delete;
  RankFftPoisson& operator=(const RankFftPoisson&) = delete;
  static bool supports(const PoissonSpec& global_spec, const Decomposition& decomposition);

  // rhs and x on the block's ghosted Layout (Layout::of its cells); x's ghosts are left to the
  // caller. The report's residual is the true one, over the whole grid. Collective.
  SolveReport solve(const double* rhs, double* x) override;
  std::string name() const override { return "fft across ranks"; }
  const Layout& layout() const { return layout_; }

 private:
  using Range = std::array<index_t, 2>;
  Range x_slab(int r) const { return {nx_ * r / ranks_, nx_ * (r + 1) / ranks_}; }
  Range mode_slab(int r) const { return {modes_ * r / ranks_, modes_ * (r + 1) / ranks_}; }
  Range cells(int r, int d) const;
  void blocks_to_slabs(const double* rhs, double mean, double scale);
  void slabs_to_blocks(double* x);
  void planes_to_modes();
  void modes_to_planes();
  double residual(const double* rhs, double mean, const double* x, double& rhs_norm);

  Decomposition decomposition_;
  int rank_ = 0, ranks_ = 1;
  MPI_Comm comm_;
  BlockHalo halo_;  // the residual's ghost layer
  Layout layout_;
  index_t nx_ = 1, ny_ = 1, nz_ = 1, plane_ = 1, modes_ = 1;
  std::vector<double> slab_real_;                      // my x-planes, [i - x0][j * nz + k]
  std::vector<std::complex<double>> slab_spectral_;    // my x-planes' spectra, [i - x0][m]
  std::vector<std::complex<double>> mode_columns_;     // my modes over all x, [i][m - m0]
  std::vector<double> c_prime_, inv_denominator_, send_, receive_, ghosted_;
  std::vector<unsigned char> pinned_;
  std::vector<int> send_counts_, send_offsets_, receive_counts_, receive_offsets_;
  void* forward_ = nullptr;  // fftw plans of one plane
  void* backward_ = nullptr;
};

}  // namespace fluidbed
#endif
