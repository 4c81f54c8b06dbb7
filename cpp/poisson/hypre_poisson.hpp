// The pressure equation of poisson/poisson.hpp solved across MPI ranks with hypre's structured
// interface: each rank holds one block of the decomposition (core/decomposition.hpp) and hands
// in that block only. Same operator (7-point, 5-point in 2-D, cell-centred; Neumann drops the
// outside neighbour, Dirichlet mirrors it with a minus sign), same tolerance semantics
// (||rhs - lap(x)|| / ||rhs|| <= tolerance or ||rhs - lap(x)|| <= absolute_tolerance, norms
// over the whole grid), same singular convention (no Dirichlet side: the global mean of rhs is
// removed first and x leaves with zero global mean) as MultigridCG and FftPoisson, so a run on
// one rank and on many solve the same discrete system.
//
// Block arrays (rhs and x) use the ghosted block Layout of BlockHalo (layout() here is the same
// Layout::of of the rank's cells): the gas solver hands its fields as they are. Only interior
// cells of rhs are read; x is the initial guess on entry (interior) and the solution on exit,
// its neighbour and periodic ghosts filled by a BlockHalo exchange (wall ghosts untouched, as
// MultigridCG leaves them).
//
// hypre sees A = -lap (symmetric positive semi-definite, as PCG requires) and b = -rhs; its
// grid has one box per rank and the period set along the periodic directions, so the
// wrap-around couplings are hypre's own. Compiled only where CMake found MPI and hypre.
//
// Periodic cell counts matter to hypre's multigrid (measured with hypre 2.26, walled x,
// periodic y, tolerance 1e-10): PFMG halves a periodic direction only while its count is even,
// so what is left, the count's odd factor m, bounds its coarsening. With m = 1 or 3 (256, 384,
// 48) PCG takes 13-15 iterations; 252 = 4 * 63 takes 35 and 254 = 2 * 127 takes 92 (on 256
// cells along x); an odd count of a few hundred (251, 383) does not reach 1e-10 in 200, and
// 96 x 47 x 47 (two odd periodic directions) stalls CG after two iterations. Small odd counts
// (the tests' 9, 15, 19) still converge. The report always carries the true residual, so a
// stalled solve is seen, not hidden; choose periodic counts 2^k * (1 or 3), as the paper's
// grids are, or use MultigridCG, which coarsens any count. SMG fails outright on such counts
// and is refused there (hypre_poisson.cpp).
#pragma once
#if defined(FLUIDBED_WITH_MPI) && defined(FLUIDBED_WITH_HYPRE)
#include <mpi.h>

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "core/block_halo.hpp"
#include "core/decomposition.hpp"
#include "poisson/poisson.hpp"

namespace fluidbed {

enum class HyprePreconditioner : std::uint8_t {
  // semicoarsening geometric multigrid, weighted-Jacobi smoothing, Galerkin coarse operators:
  // the default, the fastest measured (benchmarks/README.md). Its red-black Gauss-Seidel
  // variant (which hypre pairs with non-Galerkin coarse operators) was 10-15 % faster where it
  // worked but stalled CG at 1e-8..1e-10 on small, mildly anisotropic layers (20 x 16).
  pfmg,
  // hypre's semicoarsening multigrid with line/plane solves: fewer, far dearer iterations, and
  // periodic directions of 2^k or 3 * 2^k cells only
  smg,
};

// "pfmg" / "smg"; throws std::invalid_argument naming the value otherwise.
HyprePreconditioner hypre_preconditioner_from(const std::string& name);

class HyprePoisson : public PoissonSolver {
 public:
  // global_spec: the whole grid and its conditions; decomposition: how it is cut (its cells and
  // periodic flags must agree with global_spec); rank: this process's rank in comm, whose size
  // must be the decomposition's rank count. Every block needs at least two cells along every
  // direction the grid has more than one (BlockHalo's layout has no ghosts otherwise): a split
  // finer than that throws std::invalid_argument. Collective over comm.
  HyprePoisson(const PoissonSpec& global_spec, const Decomposition& decomposition, int rank, MPI_Comm comm,
               HyprePreconditioner preconditioner = HyprePreconditioner::pfmg);
  ~HyprePoisson() override;
  HyprePoisson(const HyprePoisson&) = delete;
  HyprePoisson& operator=(const HyprePoisson&) = delete;

  // Collective. rhs and x on layout(); see the header comment.
  SolveReport solve(const double* rhs, double* x) override;

  const Layout& layout() const { return halo_.layout(); }
  // spec() is the whole grid's; tolerance (relative, global 2-norms), absolute_tolerance and
  // max_iterations are PoissonSolver's.
  std::string name() const override;

 private:
  struct Handles;  // hypre's objects, kept out of this header

  void build_matrix();
  void to_hypre(void* vector, const double* block) const;    // interior of block -> vector
  void from_hypre(void* vector, double* block) const;        // vector -> interior of block
  double global_sum(double local) const;

  HyprePreconditioner preconditioner_;
  MPI_Comm comm_;
  BlockHalo halo_;
  int dims_ = 0;                      // hypre's dimension: the directions with more than one cell
  std::array<int, 3> axis_{};         // hypre axis h is fluidbed direction axis_[h]
  std::array<int, 3> lower_{}, upper_{}, value_lower_{}, value_upper_{};  // hypre index boxes
  std::vector<double> b_, r_;         // scratch on layout()
  std::unique_ptr<Handles> h_;
};

}  // namespace fluidbed
#endif
