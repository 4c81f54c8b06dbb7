#include "poisson/multigrid.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace fluidbed {

namespace {

constexpr index_t kDirectCoarseCells = 512;

// Directions that can be halved together: every active direction even and at least 4 cells.
bool can_coarsen(const PoissonSpec& s) {
  bool any = false;
  for (int d = 0; d < 3; ++d) {
    if (s.cells[d] == 1) continue;
    if (s.cells[d] % 2 != 0 || s.cells[d] < 4) return false;
    any = true;
  }
  return any;
}

}  // namespace

MultigridCG::MultigridCG(const PoissonSpec& spec) {
  spec.validate();
  if (!row_stencil_applies(spec))
    throw std::invalid_argument("multigrid: needs at least 2 cells along x and y");
  spec_ = spec;
  Level top;
  top.spec = spec;
  levels_.push_back(top);
  while (can_coarsen(levels_.back().spec)) {
    Level c;
    c.spec = levels_.back().spec;
    for (int d = 0; d < 3; ++d) {
      if (c.spec.cells[d] == 1) continue;
      c.spec.cells[d] /= 2;
      c.spec.spacing[d] *= 2.0;
      c.coarsened[d] = true;
    }
    levels_.push_back(c);
  }
  for (auto& lv : levels_) {
    lv.L = lv.spec.layout();
    lv.x.assign(lv.L.size, 0.0);
    lv.b.assign(lv.L.size, 0.0);
    lv.r.assign(lv.L.size, 0.0);
    lv.diag = build_diagonal(lv.spec);
    lv.inv_diag.assign(lv.L.size, 0.0);
    for (index_t q = 0; q < lv.L.size; ++q)
      lv.inv_diag[q] = lv.diag[q] > 0.0 ? 1.0 / lv.diag[q] : 0.0;
    lv.S = make_row_stencil(lv.spec, lv.diag.data());
  }
  const Layout L = levels_[0].L;
  r_.assign(L.size, 0.0);
  z_.assign(L.size, 0.0);
  p_.assign(L.size, 0.0);
  q_.assign(L.size, 0.0);
  b_.assign(L.size, 0.0);
  x_.assign(L.size, 0.0);
  const Layout& Lc = levels_.back().L;
  if (Lc.interior_count() <= kDirectCoarseCells) {
    factor_coarsest();
  } else {
    const index_t m = std::max({Lc.n[0], Lc.n[1], Lc.n[2]});
    coarse_sweeps_ = static_cast<int>(std::min<index_t>(2 * m + 20, 2000));
  }
}

void MultigridCG::smooth(Level& lv, int color) {
  fill_halo(lv.x.data(), lv.L, lv.spec.periodic_halo());
  const RowStencil S = lv.S;
  double* x = lv.x.data();
  const double* b = lv.b.data();
  const double* inv = lv.inv_diag.data();
  const index_t n = S.inner();
  for_each(S.rows(), [=](index_t row) {
    index_t base, parity;
    S.origin(row, base, parity);
    for (index_t m = (parity + color) & 1; m < n; m += 2) {
      const index_t q = base + m;
      x[q] = (b[q] + S.neighbours(x, q)) * inv[q];
    }
  });
}

void MultigridCG::residual(Level& lv) {
  fill_halo(lv.x.data(), lv.L, lv.spec.periodic_halo());
  const RowStencil S = lv.S;
  const double* x = lv.x.data();
  const double* b = lv.b.data();
  double* r = lv.r.data();
  const index_t n = S.inner();
  for_each(S.rows(), [=](index_t row) {
    index_t base, parity;
    S.origin(row, base, parity);
    for (index_t m = 0; m < n; ++m) r[base + m] = b[base + m] - S.apply(x, base + m);
  });
}

// Per-direction weights of the 1-D cell-centred linear prolongation: fine cell f takes 3/4 of its
// parent and 1/4 of the parent's neighbour on f's side; outside a Neumann boundary that
// neighbour is the parent itself, outside a Dirichlet boundary its negative.
namespace {
struct Taps {
  index_t idx[4];
  double w[4];
  int count;
};

inline Taps restriction_taps(index_t I, index_t nc, bool coarsened, PoissonBC lo, PoissonBC hi) {
  Taps t{};
  if (!coarsened) {
    t.idx[0] = I;
    t.w[0] = 1.0;
    t.count = 1;
    return t;
  }
  const index_t nf = 2 * nc;
  const double base[4] = {0.125, 0.375, 0.375, 0.125};  // (1/4, 3/4, 3/4, 1/4) / 2
  t.count = 0;
  for (int o = -1; o <= 2; ++o) {
    index_t f = 2 * I + o;
    double w = base[o + 1];
    if (f < 0) {
      if (lo != PoissonBC::periodic) continue;
      f += nf;
    } else if (f >= nf) {
      if (hi != PoissonBC::periodic) continue;
      f -= nf;
    }
    if (f == 0 && o == 0 && lo != PoissonBC::periodic)
      w += lo == PoissonBC::neumann ? 0.125 : -0.125;
    if (f == nf - 1 && o == 1 && hi != PoissonBC::periodic)
      w += hi == PoissonBC::neumann ? 0.125 : -0.125;
    t.idx[t.count] = f;
    t.w[t.count] = w;
    ++t.count;
  }
  return t;
}

inline Taps prolongation_taps(index_t f, index_t nc, bool coarsened, PoissonBC lo, PoissonBC hi) {
  Taps t{};
  if (!coarsened) {
    t.idx[0] = f;
    t.w[0] = 1.0;
    t.count = 1;
    return t;
  }
  const index_t I = f / 2;
  index_t nbr = (f % 2 == 0) ? I - 1 : I + 1;
  t.idx[0] = I;
  t.w[0] = 0.75;
  t.count = 1;
  if (nbr < 0 || nbr >= nc) {
    const PoissonBC side = nbr < 0 ? lo : hi;
    if (side == PoissonBC::periodic) {
      nbr = nbr < 0 ? nbr + nc : nbr - nc;
    } else {
      t.w[0] += side == PoissonBC::neumann ? 0.25 : -0.25;
      return t;
    }
  }
  t.idx[1] = nbr;
  t.w[1] = 0.25;
  t.count = 2;
  return t;
}
}  // namespace

void MultigridCG::restrict_residual(const Level& fine, Level& coarse) {
  const Layout Lf = fine.L, Lc = coarse.L;
  const auto cz = coarse.coarsened;
  const auto lo = coarse.spec.lo, hi = coarse.spec.hi;
  const double* r = fine.r.data();
  double* b = coarse.b.data();
  for_each_cell(Lc.n[0], Lc.n[1], Lc.n[2], [=](index_t I, index_t J, index_t K) {
    const Taps tx = restriction_taps(I, Lc.n[0], cz[0], lo[0], hi[0]);
    const Taps ty = restriction_taps(J, Lc.n[1], cz[1], lo[1], hi[1]);
    const Taps tz = restriction_taps(K, Lc.n[2], cz[2], lo[2], hi[2]);
    double sum = 0.0;
    for (int a = 0; a < tx.count; ++a)
      for (int c = 0; c < ty.count; ++c) {
        const double wxy = tx.w[a] * ty.w[c];
        const index_t row = Lf.at(tx.idx[a], ty.idx[c], 0);
        for (int e = 0; e < tz.count; ++e) sum += wxy * tz.w[e] * r[row + tz.idx[e]];
      }
    b[Lc.at(I, J, K)] = sum;
  });
}

void MultigridCG::prolong_add(const Level& coarse, Level& fine) {
  const Layout Lf = fine.L, Lc = coarse.L;
  const auto cz = coarse.coarsened;
  const auto lo = coarse.spec.lo, hi = coarse.spec.hi;
  const double* xc = coarse.x.data();
  double* xf = fine.x.data();
  for_each_cell(Lf.n[0], Lf.n[1], Lf.n[2], [=](index_t i, index_t j, index_t k) {
    const Taps tx = prolongation_taps(i, Lc.n[0], cz[0], lo[0], hi[0]);
    const Taps ty = prolongation_taps(j, Lc.n[1], cz[1], lo[1], hi[1]);
    const Taps tz = prolongation_taps(k, Lc.n[2], cz[2], lo[2], hi[2]);
    double sum = 0.0;
    for (int a = 0; a < tx.count; ++a)
      for (int c = 0; c < ty.count; ++c) {
        const double wxy = tx.w[a] * ty.w[c];
        const index_t row = Lc.at(tx.idx[a], ty.idx[c], 0);
        for (int e = 0; e < tz.count; ++e) sum += wxy * tz.w[e] * xc[row + tz.idx[e]];
      }
    xf[Lf.at(i, j, k)] += sum;
  });
}

void MultigridCG::factor_coarsest() {
  Level& lv = levels_.back();
  const Layout L = lv.L;
  const index_t N = L.interior_count();
  const NegLaplacian A(lv.spec);
  std::vector<double> e(L.size, 0.0);
  cholesky_.assign(static_cast<std::size_t>(N * N), 0.0);
  auto linear = [&](index_t i, index_t j, index_t k) { return (i * L.n[1] + j) * L.n[2] + k; };
  for (index_t i = 0; i < L.n[0]; ++i)
    for (index_t j = 0; j < L.n[1]; ++j)
      for (index_t k = 0; k < L.n[2]; ++k) {
        std::fill(e.begin(), e.end(), 0.0);
        e[L.at(i, j, k)] = 1.0;
        fill_halo(e.data(), L, lv.spec.periodic_halo());
        const index_t col = linear(i, j, k);
        for (index_t a = 0; a < L.n[0]; ++a)
          for (index_t b = 0; b < L.n[1]; ++b)
            for (index_t c = 0; c < L.n[2]; ++c)
              cholesky_[linear(a, b, c) * N + col] = A.apply(e.data(), a, b, c);
      }
  // A singular (pure Neumann / periodic) operator gets a rank-one term along the constants: the
  // regularised matrix is SPD and returns the zero-mean solution of a consistent system.
  if (lv.spec.singular()) {
    double scale = 0.0;
    for (index_t r = 0; r < N; ++r) scale = std::max(scale, cholesky_[r * N + r]);
    for (index_t r = 0; r < N; ++r)
      for (index_t c = 0; c < N; ++c) cholesky_[r * N + c] += scale / static_cast<double>(N);
  }
  for (index_t c = 0; c < N; ++c) {
    double d = cholesky_[c * N + c];
    for (index_t m = 0; m < c; ++m) d -= cholesky_[c * N + m] * cholesky_[c * N + m];
    if (!(d > 0.0)) throw std::runtime_error("multigrid: coarsest operator is not positive definite");
    d = std::sqrt(d);
    cholesky_[c * N + c] = d;
    for (index_t r = c + 1; r < N; ++r) {
      double v = cholesky_[r * N + c];
      for (index_t m = 0; m < c; ++m) v -= cholesky_[r * N + m] * cholesky_[c * N + m];
      cholesky_[r * N + c] = v / d;
    }
  }
  coarse_rhs_.assign(static_cast<std::size_t>(N), 0.0);
}

void MultigridCG::coarse_solve(Level& lv) {
  const Layout L = lv.L;
  if (!cholesky_.empty()) {
    const index_t N = L.interior_count();
    index_t r = 0;
    for (index_t i = 0; i < L.n[0]; ++i)
      for (index_t j = 0; j < L.n[1]; ++j)
        for (index_t k = 0; k < L.n[2]; ++k) coarse_rhs_[r++] = lv.b[L.at(i, j, k)];
    for (index_t a = 0; a < N; ++a) {  // forward
      double v = coarse_rhs_[a];
      for (index_t m = 0; m < a; ++m) v -= cholesky_[a * N + m] * coarse_rhs_[m];
      coarse_rhs_[a] = v / cholesky_[a * N + a];
    }
    for (index_t a = N - 1; a >= 0; --a) {  // backward with the transpose
      double v = coarse_rhs_[a];
      for (index_t m = a + 1; m < N; ++m) v -= cholesky_[m * N + a] * coarse_rhs_[m];
      coarse_rhs_[a] = v / cholesky_[a * N + a];
    }
    r = 0;
    for (index_t i = 0; i < L.n[0]; ++i)
      for (index_t j = 0; j < L.n[1]; ++j)
        for (index_t k = 0; k < L.n[2]; ++k) lv.x[L.at(i, j, k)] = coarse_rhs_[r++];
    return;
  }
  std::fill(lv.x.begin(), lv.x.end(), 0.0);
  for (int s = 0; s < coarse_sweeps_; ++s) {
    smooth(lv, 0);
    smooth(lv, 1);
    smooth(lv, 1);
    smooth(lv, 0);
  }
}

void MultigridCG::vcycle(std::size_t l) {
  Level& lv = levels_[l];
  if (l + 1 == levels_.size()) {
    coarse_solve(lv);
    return;
  }
  double* xl = lv.x.data();
  for_each(lv.L.size, [=](index_t c) { xl[c] = 0.0; });
  for (int s = 0; s < smoothing_sweeps; ++s) {
    smooth(lv, 0);
    smooth(lv, 1);
  }
  residual(lv);
  restrict_residual(lv, levels_[l + 1]);
  vcycle(l + 1);
  prolong_add(levels_[l + 1], lv);
  for (int s = 0; s < smoothing_sweeps; ++s) {
    smooth(lv, 1);
    smooth(lv, 0);
  }
}

void MultigridCG::precondition(const double* r, double* z) {
  Level& top = levels_[0];
  interior_copy(top.L, r, top.b.data());
  vcycle(0);
  interior_copy(top.L, top.x.data(), z);
}

SolveReport MultigridCG::solve(const double* rhs, double* x_out) {
  const Layout L = levels_[0].L;
  const RowStencil S = levels_[0].S;
  const HaloRules halo = spec_.periodic_halo();
  const bool singular = spec_.singular();
  const index_t size = L.size, n = S.inner();
  double* b = b_.data();
  double* r = r_.data();
  double* z = z_.data();
  double* p = p_.data();
  double* q = q_.data();
  double* x = x_.data();  // ghosts of bounded sides stay zero
  for_each(size, [=](index_t c) {
    x[c] = 0.0;
    b[c] = 0.0;
  });
  for_each_cell(L.n[0], L.n[1], L.n[2], [=](index_t i, index_t j, index_t k) {
    const index_t c = L.at(i, j, k);
    b[c] = -rhs[c];
    x[c] = x_out[c];
  });
  if (singular) remove_mean(L, b);
  SolveReport rep;
  rep.rhs_norm = std::sqrt(row_sum(S, [=](index_t c) { return b[c] * b[c]; }));
  if (rep.rhs_norm == 0.0) {
    for_each_cell(L.n[0], L.n[1], L.n[2],
                  [=](index_t i, index_t j, index_t k) { x_out[L.at(i, j, k)] = 0.0; });
    return rep;
  }
  const double target = std::max(tolerance * rep.rhs_norm, absolute_tolerance);
  auto compute_residual = [&]() {
    fill_halo(x, L, halo);
    return std::sqrt(row_sum(S, [=](index_t c) {
      r[c] = b[c] - S.apply(x, c);
      return r[c] * r[c];
    }));
  };
  double rnorm = compute_residual();
  double rz_old = 0.0;
  int it = 0;
  (void)n;
  while (rnorm > target && it < max_iterations) {
    precondition(r, z);
    if (singular) remove_mean(L, z);
    const double rz = row_sum(S, [=](index_t c) { return r[c] * z[c]; });
    const double beta = it == 0 ? 0.0 : rz / rz_old;
    for_each(size, [=](index_t c) { p[c] = z[c] + beta * p[c]; });
    fill_halo(p, L, halo);
    const double pq = row_sum(S, [=](index_t c) {
      q[c] = S.apply(p, c);
      return p[c] * q[c];
    });
    const double alpha = rz / pq;
    rnorm = std::sqrt(row_sum(S, [=](index_t c) {
      x[c] += alpha * p[c];
      r[c] -= alpha * q[c];
      return r[c] * r[c];
    }));
    rz_old = rz;
    ++it;
  }
  if (singular) remove_mean(L, x);
  rep.iterations = it;
  rep.relative_residual = compute_residual() / rep.rhs_norm;
  for_each_cell(L.n[0], L.n[1], L.n[2], [=](index_t i, index_t j, index_t k) {
    const index_t c = L.at(i, j, k);
    x_out[c] = x[c];
  });
  fill_halo(x_out, L, halo);
  return rep;
}

}  // namespace fluidbed
