#include "poisson/multigrid.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace fluidbed {

namespace {

constexpr index_t kDirectCoarseCells = 512;
constexpr index_t kSerialLevelCells = 8192;

// for_each on large levels, a plain loop on small ones
template <class Body>
inline void level_for(bool parallel, index_t n, Body&& body) {
  if (parallel)
    for_each(n, body);
  else
    for (index_t i = 0; i < n; ++i) body(i);
}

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
    lv.line_diag = build_line_diagonal(lv.spec, lv.end_lo, lv.end_hi);
    lv.S = make_row_stencil(lv.spec, lv.line_diag.data(), lv.end_lo, lv.end_hi);
    lv.parallel = lv.L.interior_count() >= kSerialLevelCells;
    for (int d = 0; d < 3; ++d) {
      const index_t ext = lv.L.e[d];
      lv.tap_start[d].assign(static_cast<std::size_t>(ext), 0);
      lv.tap_weight[d].assign(static_cast<std::size_t>(ext * 4), 0.0);
      for (index_t a = 0; a < ext; ++a) {
        const index_t I = a - lv.L.g[d];
        if (!lv.coarsened[d]) {
          lv.tap_start[d][a] = I;
          lv.tap_weight[d][a * 4] = 1.0;
          continue;
        }
        const index_t nf = 2 * lv.L.n[d];
        const double base[4] = {0.125, 0.375, 0.375, 0.125};  // (1/4, 3/4, 3/4, 1/4) / 2
        index_t start = 2 * I - 1;
        // keep the four taps inside the fine storage (-1..nf); weights outside the fine cells
        // are zero, and fine ghosts hold zero anyway
        index_t first = std::max<index_t>(start, -1);
        first = std::min<index_t>(first, nf - 3);
        lv.tap_start[d][a] = first;
        for (int p = 0; p < 4; ++p) {
          const index_t f = first + p;
          const int o = static_cast<int>(f - start);
          const bool real = f >= 0 && f < nf && o >= 0 && o < 4;
          lv.tap_weight[d][a * 4 + p] = real ? base[o] : 0.0;
        }
      }
    }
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
  fill_halo(lv.x.data(), lv.L, lv.spec.periodic_halo(), lv.parallel);
  const RowStencil S = lv.S;
  double* x = lv.x.data();
  const double* b = lv.b.data();
  const index_t n = S.inner();
  level_for(lv.parallel, S.rows(), [=](index_t row) {
    index_t base, parity;
    S.origin(row, base, parity);
    const double dl = S.line_diag[row];
    const double inv_mid = 1.0 / dl;  // multiply, not divide, in the inner loop
    index_t m = (parity + color) & 1;
    if (m == 0) {
      x[base] = (b[base] + S.neighbours(x, base)) / S.diag(dl, 0, n);
      m += 2;
    }
    for (; m < n - 1; m += 2) {
      const index_t q = base + m;
      x[q] = (b[q] + S.neighbours(x, q)) * inv_mid;
    }
    if (m == n - 1) x[base + m] = (b[base + m] + S.neighbours(x, base + m)) / S.diag(dl, m, n);
  });
}

// Both colours in one pass over memory (2-D): the rows of a chunk get the first colour in order,
// and the second colour one row behind, once its three neighbouring rows have the first colour;
// the two end rows of each chunk get the second colour after all chunks are through (their
// neighbours lie in other chunks). The result is exactly the two separate colour sweeps.
void MultigridCG::smooth_pair(Level& lv, int first) {
  if (lv.S.three_d) {
    smooth(lv, first);
    smooth(lv, 1 - first);
    return;
  }
  const HaloRules halo = lv.spec.periodic_halo();
  fill_halo(lv.x.data(), lv.L, halo, lv.parallel);
  const RowStencil S = lv.S;
  const Layout L = lv.L;
  double* x = lv.x.data();
  const double* b = lv.b.data();
  const index_t n = S.inner(), rows = S.rows();
  const bool y_periodic = lv.spec.lo[1] == PoissonBC::periodic;
  auto update_row = [=](index_t i, int color) {
    const index_t base = L.at(i, 0, 0);
    const double dl = S.line_diag[i];
    const double inv_mid = 1.0 / dl;
    index_t m = (i + color) & 1;
    if (m == 0) {
      x[base] = (b[base] + S.neighbours(x, base)) / S.diag(dl, 0, n);
      m += 2;
    }
    for (; m < n - 1; m += 2) {
      const index_t q = base + m;
      x[q] = (b[q] + S.neighbours(x, q)) * inv_mid;
    }
    if (m == n - 1) x[base + m] = (b[base + m] + S.neighbours(x, base + m)) / S.diag(dl, m, n);
    if (y_periodic) {  // this row's own ghosts, read by the other colour of the same row
      x[base - 1] = x[base + n - 1];
      x[base + n] = x[base];
    }
  };
  const index_t chunks = lv.parallel ? std::max<index_t>(1, std::min<index_t>(max_threads(), rows / 4)) : 1;
  const int second = 1 - first;
  auto chunk_first = [=](index_t t) { return rows * t / chunks; };
  auto run = [&](auto&& body) {
    if (chunks > 1)
      for_each(chunks, body);
    else
      body(0);
  };
  run([=](index_t t) {
    const index_t r0 = chunk_first(t), r1 = chunk_first(t + 1);
    for (index_t i = r0; i < r1; ++i) {
      update_row(i, first);
      if (i - 1 >= r0 + 1) update_row(i - 1, second);
    }
  });
  fill_halo(x, L, halo, lv.parallel);
  run([=](index_t t) {
    const index_t r0 = chunk_first(t), r1 = chunk_first(t + 1);
    if (r1 > r0) update_row(r0, second);
    if (r1 - 1 > r0) update_row(r1 - 1, second);
  });
}

void MultigridCG::residual(Level& lv) {
  fill_halo(lv.x.data(), lv.L, lv.spec.periodic_halo(), lv.parallel);
  const RowStencil S = lv.S;
  const double* x = lv.x.data();
  const double* b = lv.b.data();
  double* r = lv.r.data();
  const index_t n = S.inner();
  level_for(lv.parallel, S.rows(), [=](index_t row) {
    index_t base, parity;
    S.origin(row, base, parity);
    const double dl = S.line_diag[row];
    for (index_t m = 0; m < n; ++m) {
      const index_t q = base + m;
      r[q] = b[q] - (S.diag(dl, m, n) * x[q] - S.neighbours(x, q));
    }
  });
}

// Restriction R = P^T / 2^d, P the cell-centred (bi/tri)linear prolongation: fine cell f takes
// 3/4 of its parent and 1/4 of the parent's neighbour on f's side, the neighbour outside the box
// being the ghost of the boundary rule. P^T gathers the fine residual into coarse cells and
// coarse ghosts alike (fine ghosts hold zero), then folds the ghosts back (adjoint of the fill).
void MultigridCG::restrict_residual(const Level& fine, Level& coarse) {
  const Layout Lf = fine.L, Lc = coarse.L;
  const double* r = fine.r.data();
  double* b = coarse.b.data();
  const index_t* t0 = coarse.tap_start[0].data();
  const index_t* t1 = coarse.tap_start[1].data();
  const double* w0 = coarse.tap_weight[0].data();
  const double* w1 = coarse.tap_weight[1].data();
  const bool three_d = Lf.n[2] > 1;
  // along the contiguous direction: interior coarse cells use the fixed 4-tap formula (the fine
  // ghosts they touch hold zero), the two coarse ghosts take 1/8 of the end fine cell
  const index_t nc = three_d ? Lc.n[2] : Lc.n[1];
  const index_t nf = 2 * nc;
  auto line = [=](const double* rf, double w, double* out) {
    for (index_t J = 0; J < nc; ++J)
      out[J] += w * (0.125 * (rf[2 * J - 1] + rf[2 * J + 2]) + 0.375 * (rf[2 * J] + rf[2 * J + 1]));
    out[-1] += w * 0.125 * rf[0];
    out[nc] += w * 0.125 * rf[nf - 1];
  };
  if (!three_d) {
    level_for(fine.parallel, Lc.e[0], [=](index_t a) {
      double* out = b + Lc.at(a - Lc.g[0], 0, 0);
      for (index_t J = -1; J <= nc; ++J) out[J] = 0.0;
      for (int p = 0; p < 4; ++p) {
        const double wa = w0[a * 4 + p];
        if (wa != 0.0) line(r + Lf.at(t0[a] + p, 0, 0), wa, out);
      }
    });
  } else {
    const index_t e1 = Lc.e[1];
    level_for(fine.parallel, Lc.e[0] * e1, [=](index_t ac) {
      const index_t a = ac / e1, c = ac % e1;
      double* out = b + Lc.at(a - Lc.g[0], c - Lc.g[1], 0);
      for (index_t K = -1; K <= nc; ++K) out[K] = 0.0;
      for (int p = 0; p < 4; ++p) {
        const double wa = w0[a * 4 + p];
        if (wa == 0.0) continue;
        for (int q = 0; q < 4; ++q) {
          const double w = wa * w1[c * 4 + q];
          if (w != 0.0) line(r + Lf.at(t0[a] + p, t1[c] + q, 0), w, out);
        }
      }
    });
  }
  fold_halo(b, Lc, coarse.spec.boundary_halo(), coarse.parallel);
}

void MultigridCG::prolong_add(Level& coarse, Level& fine) {
  fill_halo(coarse.x.data(), coarse.L, coarse.spec.boundary_halo(), coarse.parallel);
  const Layout Lf = fine.L, Lc = coarse.L;
  const double* xc = coarse.x.data();
  double* xf = fine.x.data();
  if (Lf.n[2] == 1) {
    const index_t n1 = Lf.n[1];
    level_for(fine.parallel, Lf.n[0], [=](index_t i) {
      const index_t I = i >> 1, Ia = I + ((i & 1) ? 1 : -1);
      const double* c0 = xc + Lc.at(I, 0, 0);
      const double* c1 = xc + Lc.at(Ia, 0, 0);
      double* f = xf + Lf.at(i, 0, 0);
      for (index_t j = 0; j < n1; ++j) {
        const index_t J = j >> 1, Ja = J + ((j & 1) ? 1 : -1);
        f[j] += 0.75 * (0.75 * c0[J] + 0.25 * c0[Ja]) + 0.25 * (0.75 * c1[J] + 0.25 * c1[Ja]);
      }
    });
    return;
  }
  const index_t n1 = Lf.n[1], n2 = Lf.n[2];
  level_for(fine.parallel, Lf.n[0] * n1, [=](index_t line) {
    const index_t i = line / n1, j = line % n1;
    const index_t I = i >> 1, Ia = I + ((i & 1) ? 1 : -1);
    const index_t J = j >> 1, Ja = J + ((j & 1) ? 1 : -1);
    const double* c00 = xc + Lc.at(I, J, 0);
    const double* c01 = xc + Lc.at(I, Ja, 0);
    const double* c10 = xc + Lc.at(Ia, J, 0);
    const double* c11 = xc + Lc.at(Ia, Ja, 0);
    double* f = xf + Lf.at(i, j, 0);
    for (index_t k = 0; k < n2; ++k) {
      const index_t K = k >> 1, Ka = K + ((k & 1) ? 1 : -1);
      const double v00 = 0.75 * c00[K] + 0.25 * c00[Ka];
      const double v01 = 0.75 * c01[K] + 0.25 * c01[Ka];
      const double v10 = 0.75 * c10[K] + 0.25 * c10[Ka];
      const double v11 = 0.75 * c11[K] + 0.25 * c11[Ka];
      f[k] += 0.75 * (0.75 * v00 + 0.25 * v01) + 0.25 * (0.75 * v10 + 0.25 * v11);
    }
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
  level_for(lv.parallel, lv.L.size, [=](index_t c) { xl[c] = 0.0; });
  for (int s = 0; s < smoothing_sweeps; ++s) smooth_pair(lv, 0);
  residual(lv);
  restrict_residual(lv, levels_[l + 1]);
  vcycle(l + 1);
  prolong_add(levels_[l + 1], lv);
  for (int s = 0; s < smoothing_sweeps; ++s) smooth_pair(lv, 1);
}

// z = M r, one V-cycle on level 0 run in place on the CG vectors (buffers swapped in and out,
// no copies; their ghosts of bounded sides stay zero as the stencils require).
void MultigridCG::precondition() {
  std::swap(levels_[0].b, r_);
  std::swap(levels_[0].x, z_);
  vcycle(0);
  std::swap(levels_[0].b, r_);
  std::swap(levels_[0].x, z_);
}

SolveReport MultigridCG::solve(const double* rhs, double* x_out) {
  const Layout L = levels_[0].L;
  const RowStencil S = levels_[0].S;
  const HaloRules halo = spec_.periodic_halo();
  const bool singular = spec_.singular();
  const index_t size = L.size;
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
    return std::sqrt(row_sum_diag(S, [=](index_t c, double d) {
      r[c] = b[c] - (d * x[c] - S.neighbours(x, c));
      return r[c] * r[c];
    }));
  };
  double rnorm = compute_residual();
  double rz_old = 0.0;
  int it = 0;
  while (rnorm > target && it < max_iterations) {
    precondition();  // z = M r; its mean is irrelevant (r has zero sum, A kills constants)
    const double rz = row_sum(S, [=](index_t c) { return r[c] * z[c]; });
    const double beta = it == 0 ? 0.0 : rz / rz_old;
    for_each(size, [=](index_t c) { p[c] = z[c] + beta * p[c]; });
    fill_halo(p, L, halo);
    const double pq = row_sum_diag(S, [=](index_t c, double d) {
      q[c] = d * p[c] - S.neighbours(p, c);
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
