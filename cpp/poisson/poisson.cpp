#include "poisson/poisson.hpp"

#include <stdexcept>

namespace fluidbed {

bool PoissonSpec::singular() const {
  for (int d = 0; d < 3; ++d) {
    if (cells[d] == 1) continue;
    if (lo[d] == PoissonBC::dirichlet || hi[d] == PoissonBC::dirichlet) return false;
  }
  return true;
}

HaloRules PoissonSpec::periodic_halo() const {
  HaloRules r;
  for (int d = 0; d < 3; ++d) {
    r.lo[d] = lo[d] == PoissonBC::periodic ? Halo::periodic : Halo::keep;
    r.hi[d] = hi[d] == PoissonBC::periodic ? Halo::periodic : Halo::keep;
  }
  return r;
}

void PoissonSpec::validate() const {
  for (int d = 0; d < 3; ++d) {
    if (cells[d] < 1) throw std::invalid_argument("Poisson: cell counts must be >= 1");
    if (!(spacing[d] > 0.0)) throw std::invalid_argument("Poisson: spacings must be > 0");
    if ((lo[d] == PoissonBC::periodic) != (hi[d] == PoissonBC::periodic))
      throw std::invalid_argument("Poisson: a direction is periodic on both sides or on none");
  }
}

void apply_laplacian(const PoissonSpec& spec, double* x, double* y) {
  const NegLaplacian A(spec);
  fill_halo(x, A.L, spec.periodic_halo());
  const Layout L = A.L;
  for_each_cell(L.n[0], L.n[1], L.n[2], [=](index_t i, index_t j, index_t k) {
    y[L.at(i, j, k)] = -A.apply(x, i, j, k);
  });
}

double remove_mean(const Layout& L, double* v) {
  const double mean = interior_sum_q(L, [=](index_t q) { return v[q]; }) /
                      static_cast<double>(L.interior_count());
  for_each_interior(L, [=](index_t q) { v[q] -= mean; });
  return mean;
}

HaloRules PoissonSpec::boundary_halo() const {
  HaloRules r;
  auto rule = [](PoissonBC b) {
    return b == PoissonBC::periodic ? Halo::periodic
                                    : (b == PoissonBC::neumann ? Halo::even : Halo::odd);
  };
  for (int d = 0; d < 3; ++d) {
    r.lo[d] = rule(lo[d]);
    r.hi[d] = rule(hi[d]);
  }
  return r;
}

}  // namespace fluidbed

namespace fluidbed {

bool row_stencil_applies(const PoissonSpec& spec) { return spec.cells[0] > 1 && spec.cells[1] > 1; }

std::vector<double> build_line_diagonal(const PoissonSpec& spec, double& end_lo, double& end_hi) {
  const Layout L = spec.layout();
  const bool three_d = spec.cells[2] > 1;
  auto side = [](PoissonBC b, double w) {
    // interior neighbour: w on the diagonal; Neumann: none; Dirichlet: 2 w
    return b == PoissonBC::periodic ? 0.0 : (b == PoissonBC::neumann ? -w : w);
  };
  const double wx = 1.0 / (spec.spacing[0] * spec.spacing[0]);
  const double wy = 1.0 / (spec.spacing[1] * spec.spacing[1]);
  const double wz = three_d ? 1.0 / (spec.spacing[2] * spec.spacing[2]) : 0.0;
  const double base = 2.0 * (wx + wy + wz);
  const int inner = three_d ? 2 : 1;
  const double w_inner = three_d ? wz : wy;
  end_lo = side(spec.lo[inner], w_inner);
  end_hi = side(spec.hi[inner], w_inner);
  if (L.n[inner] == 1) {  // a single cell is both ends
    end_lo += end_hi;
    end_hi = 0.0;
  }
  const index_t rows = three_d ? L.n[0] * L.n[1] : L.n[0];
  std::vector<double> d(static_cast<std::size_t>(rows), base);
  for (index_t r = 0; r < rows; ++r) {
    const index_t i = three_d ? r / L.n[1] : r;
    if (i == 0) d[r] += side(spec.lo[0], wx);
    if (i == L.n[0] - 1) d[r] += side(spec.hi[0], wx);
    if (three_d) {
      const index_t j = r % L.n[1];
      if (j == 0) d[r] += side(spec.lo[1], wy);
      if (j == L.n[1] - 1) d[r] += side(spec.hi[1], wy);
    }
  }
  return d;
}

RowStencil make_row_stencil(const PoissonSpec& spec, const double* line_diag, double end_lo,
                            double end_hi) {
  RowStencil S;
  S.L = spec.layout();
  S.three_d = spec.cells[2] > 1;
  S.wx = 1.0 / (spec.spacing[0] * spec.spacing[0]);
  S.wy = 1.0 / (spec.spacing[1] * spec.spacing[1]);
  S.wz = S.three_d ? 1.0 / (spec.spacing[2] * spec.spacing[2]) : 0.0;
  S.line_diag = line_diag;
  S.end_lo = end_lo;
  S.end_hi = end_hi;
  return S;
}

}  // namespace fluidbed
