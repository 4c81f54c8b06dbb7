// Geometric multigrid on the cell-centred grid used as the preconditioner of a conjugate
// gradient (the paper's §3.1 combination, with a geometric instead of a black-box hierarchy).
// One V-cycle: red-black Gauss-Seidel pre-smoothing (red, black), residual, restriction by the
// transpose of the prolongation, recursion, cell-centred (bi/tri)linear prolongation,
// post-smoothing in the reverse colour order; the coarsest level is solved directly (dense
// Cholesky) when small. Pre and post sweeps are adjoint and R = P^T / 2^d, so the
// preconditioner is symmetric, as CG requires.
#pragma once
#include <vector>

#include "poisson/poisson.hpp"

namespace fluidbed {

class MultigridCG : public PoissonSolver {
 public:
  explicit MultigridCG(const PoissonSpec& spec);
  SolveReport solve(const double* rhs, double* x) override;
  std::string name() const override { return "multigrid-cg"; }
  int level_count() const { return static_cast<int>(levels_.size()); }
  int smoothing_sweeps = 2;  // red-black pairs before and after the coarse correction

 private:
  struct Level {
    PoissonSpec spec;
    Layout L;
    std::array<bool, 3> coarsened{false, false, false};  // relative to the finer level
    std::vector<double> x, b, r, line_diag;
    double end_lo = 0.0, end_hi = 0.0;
    RowStencil S;
    bool parallel = true;  // false on small levels: a parallel region would cost more than the work
    // restriction into this level: per direction, for each coarse index -1..n (ghosts
    // included) the first fine index and 4 weights (1 tap along a direction not coarsened)
    std::array<std::vector<index_t>, 3> tap_start;
    std::array<std::vector<double>, 3> tap_weight;
  };
  std::vector<Level> levels_;
  std::vector<double> r_, z_, p_, q_, b_, x_;
  std::vector<double> cholesky_;  // coarsest-level factor (lower, row-major), empty if unused
  std::vector<double> coarse_rhs_;
  int coarse_sweeps_ = 0;

  void precondition();
  void vcycle(std::size_t l);
  void smooth(Level& lv, int color);
  void smooth_pair(Level& lv, int first);
  void residual(Level& lv);
  void restrict_residual(const Level& fine, Level& coarse);
  void prolong_add(Level& coarse, Level& fine);
  void coarse_solve(Level& lv);
  void factor_coarsest();
};

}  // namespace fluidbed
