// The pressure equation of the projection step: the 7-point (5-point in 2-D) cell-centred
// Laplacian, which is exactly the product of the staggered divergence and gradient, so that a
// projected velocity satisfies the discrete continuity equation to the solver tolerance.
// Boundary conditions are folded into the stencil: Neumann (zero normal gradient on the boundary
// face) drops the outside neighbour, Dirichlet (zero value on the boundary face) mirrors it with a
// minus sign; periodic neighbours come through the ghost exchange.
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/field.hpp"
#include "core/halo.hpp"

namespace fluidbed {

enum class PoissonBC : std::uint8_t { periodic, neumann, dirichlet };

struct PoissonSpec {
  std::array<index_t, 3> cells{1, 1, 1};
  std::array<double, 3> spacing{1.0, 1.0, 1.0};
  std::array<PoissonBC, 3> lo{PoissonBC::periodic, PoissonBC::periodic, PoissonBC::periodic};
  std::array<PoissonBC, 3> hi{PoissonBC::periodic, PoissonBC::periodic, PoissonBC::periodic};

  Layout layout() const { return Layout::of(cells); }
  // No Dirichlet side: constants are in the null space, the right-hand side must have zero sum.
  bool singular() const;
  // Ghost exchange for the periodic directions only (the rest is folded into the stencil).
  HaloRules periodic_halo() const;
  // Ghosts that extend a cell field consistently with the conditions: periodic copy, even
  // (Neumann), odd (Dirichlet).
  HaloRules boundary_halo() const;
  void validate() const;
};

struct SolveReport {
  int iterations = 0;
  double relative_residual = 0.0;  // ||rhs - lap(x)|| / ||rhs||
  double rhs_norm = 0.0;
};

// Solves lap(x) = rhs on the interior cells of spec.layout(); x is also the initial guess for the
// iterative solvers. For a singular problem the mean of rhs is removed and x has zero mean.
class PoissonSolver {
 public:
  virtual ~PoissonSolver() = default;
  virtual SolveReport solve(const double* rhs, double* x) = 0;
  virtual std::string name() const = 0;
  const PoissonSpec& spec() const { return spec_; }
  double tolerance = 1e-10;  // relative residual
  double absolute_tolerance = 0.0;
  int max_iterations = 200;

 protected:
  PoissonSpec spec_;
};

// Stencil of L = -lap at one cell (positive semi-definite form used by CG and the smoother):
// returns diagonal and the sum of neighbour couplings times their values.
struct NegLaplacian {
  Layout L;
  std::array<double, 3> ih2{0.0, 0.0, 0.0};
  std::array<PoissonBC, 3> lo, hi;

  NegLaplacian(const PoissonSpec& s) : L(s.layout()), lo(s.lo), hi(s.hi) {
    for (int d = 0; d < 3; ++d) ih2[d] = L.active(d) ? 1.0 / (s.spacing[d] * s.spacing[d]) : 0.0;
  }

  // diag * x_c - sum(neighbours) = (L x)_c
  inline void stencil(const double* x, index_t i, index_t j, index_t k, double& diag,
                      double& neighbours) const {
    const index_t q = L.at(i, j, k);
    const index_t idx[3] = {i, j, k};
    diag = 0.0;
    neighbours = 0.0;
    for (int d = 0; d < 3; ++d) {
      if (L.n[d] == 1) continue;
      const double w = ih2[d];
      if (idx[d] > 0 || lo[d] == PoissonBC::periodic) {
        diag += w;
        neighbours += w * x[q - L.s[d]];
      } else if (lo[d] == PoissonBC::dirichlet) {
        diag += 2.0 * w;
      }
      if (idx[d] < L.n[d] - 1 || hi[d] == PoissonBC::periodic) {
        diag += w;
        neighbours += w * x[q + L.s[d]];
      } else if (hi[d] == PoissonBC::dirichlet) {
        diag += 2.0 * w;
      }
    }
  }
  inline double apply(const double* x, index_t i, index_t j, index_t k) const {
    double diag, nb;
    stencil(x, i, j, k, diag, nb);
    return diag * x[L.at(i, j, k)] - nb;
  }
};

// y = lap(x) on the interior (x gets its periodic ghosts refreshed).
void apply_laplacian(const PoissonSpec& spec, double* x, double* y);

// Remove the interior mean of v; returns the mean removed.
double remove_mean(const Layout& L, double* v);

}  // namespace fluidbed

namespace fluidbed {

// Branch-free form of the same operator for the hot loops. The ghosts of non-periodic sides
// are held at zero so that the outside neighbour contributes nothing, and the diagonal (where
// the boundary conditions live) is stored per line of cells plus two corrections for the ends
// of the line, instead of per cell, to save memory traffic. Lines run along the contiguous
// direction (z in 3-D, y in 2-D), so the inner loop has unit stride.
struct RowStencil {
  Layout L;
  double wx = 0.0, wy = 0.0, wz = 0.0;  // 1 / h^2 per direction
  bool three_d = false;
  const double* line_diag = nullptr;    // diagonal of the line's interior cells
  double end_lo = 0.0, end_hi = 0.0;    // diagonal corrections of the first and last cell

  index_t rows() const { return three_d ? L.n[0] * L.n[1] : L.n[0]; }
  index_t inner() const { return three_d ? L.n[2] : L.n[1]; }
  // storage index of the first cell of a row and the parity (i + j) of that cell
  inline void origin(index_t row, index_t& base, index_t& parity) const {
    if (three_d) {
      const index_t i = row / L.n[1], j = row % L.n[1];
      base = L.at(i, j, 0);
      parity = i + j;
    } else {
      base = L.at(row, 0, 0);
      parity = row;
    }
  }
  inline double diag(double line, index_t m, index_t n) const {
    return line + (m == 0 ? end_lo : 0.0) + (m == n - 1 ? end_hi : 0.0);
  }
  // off-diagonal couplings: neighbours along x (s0), y (s1) and, in 3-D, z (stride 1)
  inline double neighbours(const double* x, index_t q) const {
    double v = wx * (x[q + L.s[0]] + x[q - L.s[0]]) + wy * (x[q + L.s[1]] + x[q - L.s[1]]);
    if (three_d) v += wz * (x[q + 1] + x[q - 1]);
    return v;
  }
};

// Per-line diagonals of -lap and the end corrections; fast paths need x and y active.
std::vector<double> build_line_diagonal(const PoissonSpec& spec, double& end_lo, double& end_hi);
RowStencil make_row_stencil(const PoissonSpec& spec, const double* line_diag, double end_lo,
                            double end_hi);
bool row_stencil_applies(const PoissonSpec& spec);  // x and y active

// Sum over interior cells of body(q, d) with d the diagonal at q (deterministic).
template <class Body>
inline double row_sum_diag(const RowStencil& S, Body&& body) {
  const index_t n = S.inner();
  return for_each_reduce<SumAcc>(S.rows(), [&](index_t row, SumAcc& acc) {
           index_t base, parity;
           S.origin(row, base, parity);
           const double dl = S.line_diag[row];
           double partial = 0.0;
           for (index_t m = 0; m < n; ++m) partial += body(base + m, S.diag(dl, m, n));
           acc.value += partial;
         }).value;
}

template <class Body>
inline double row_sum(const RowStencil& S, Body&& body) {
  return row_sum_diag(S, [&](index_t q, double) { return body(q); });
}

}  // namespace fluidbed
