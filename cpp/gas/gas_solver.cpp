#include "gas/gas_solver.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "core/rank_block.hpp"
#include "poisson/fft_poisson.hpp"
#include "poisson/hypre_poisson.hpp"
#include "poisson/multigrid.hpp"
#include "poisson/rank_fft_poisson.hpp"

namespace fluidbed {

namespace {

const char* axis_name(int d) { return d == 0 ? "x" : (d == 1 ? "y" : "z"); }

bool bounded(const GasSettings& s, int d) { return s.lo[d] != GasBoundary::periodic; }

// Ghost rule of the velocity component c across a side of direction d (d != c): the tangential
// velocity vanishes on an inflow face and a no-slip wall, has zero gradient at an outflow and a
// slip wall.
Halo tangential_rule(GasBoundary b) {
  switch (b) {
    case GasBoundary::periodic: return Halo::periodic;
    case GasBoundary::inflow: return Halo::odd;
    case GasBoundary::noslip_wall: return Halo::odd;
    case GasBoundary::outflow: return Halo::even;
    case GasBoundary::slip_wall: return Halo::even;
  }
  return Halo::even;
}

// body(q) over the storage indices of the index box [begin, end), with the contiguous
// direction (z in 3-D, y in 2-D where z holds one cell) innermost so that the loop vectorises.
// Every body writes its outputs at q alone and reads them only there: the iterations are
// independent (ivdep), which the compiler cannot prove for a stencil over a dozen arrays.
template <class Body>
inline void for_each_range(const Layout& L, const std::array<index_t, 3>& begin,
                           const std::array<index_t, 3>& end, Body&& body) {
  if (L.n[2] > 1) {
    const index_t nj = end[1] - begin[1];
    const index_t k0 = begin[2], k1 = end[2];
    for_each_run((end[0] - begin[0]) * nj, k1 - k0, [=](index_t line) {
      const index_t base = L.at(begin[0] + line / nj, begin[1] + line % nj, 0);
#pragma GCC ivdep
      for (index_t k = k0; k < k1; ++k) body(base + k);
    });
  } else {
    const index_t j0 = begin[1], j1 = end[1];
    for_each_run(end[0] - begin[0], j1 - j0, [=](index_t line) {
      const index_t base = L.at(begin[0] + line, 0, 0);
#pragma GCC ivdep
      for (index_t j = j0; j < j1; ++j) body(base + j);  // the y stride is 1 when nz = 1
    });
  }
}

// -div(U u) + nu div(sigma') on the faces of component C (Eqs. 2 and 4); ND active directions
// (x, y and, in 3-D, z). Second-order conservative fluxes: the momentum flux at cell centres for
// the normal part, at cell edges for the cross part.
// With CONVECTION = false only the viscous part, coefficient nu, is written.
template <int C, int ND, bool CONVECTION = true>
void explicit_kernel(const Layout L, const std::array<const double*, 3> U,
                     const std::array<const double*, 3> u, const std::array<double, 3> ih,
                     double nu, double* E, const std::array<index_t, 3>& begin,
                     const std::array<index_t, 3>& end) {
  const std::array<index_t, 3> s = L.s;
  const index_t sc = s[C];
  const double* Uc = U[C];
  const double* uc = u[C];
  for_each_range(L, begin, end, [=](index_t q) {
    // interstitial divergence of the cells on the high (q) and low (q - sc) side of the face
    double div_hi = 0.0, div_lo = 0.0;
    for (int d = 0; d < ND; ++d) {
      div_hi += (u[d][q + s[d]] - u[d][q]) * ih[d];
      div_lo += (u[d][q - sc + s[d]] - u[d][q - sc]) * ih[d];
    }
    double conv = 0.0, visc = 0.0;
    for (int d = 0; d < ND; ++d) {
      if (d == C) {
        const double F_hi = 0.25 * (Uc[q] + Uc[q + sc]) * (uc[q] + uc[q + sc]);
        const double F_lo = 0.25 * (Uc[q - sc] + Uc[q]) * (uc[q - sc] + uc[q]);
        conv += (F_hi - F_lo) * ih[C];
        const double s_hi = 2.0 * (uc[q + sc] - uc[q]) * ih[C] - (2.0 / 3.0) * div_hi;
        const double s_lo = 2.0 * (uc[q] - uc[q - sc]) * ih[C] - (2.0 / 3.0) * div_lo;
        visc += (s_hi - s_lo) * ih[C];
      } else {
        const index_t sd = s[d];
        const double* Ud = U[d];
        const double* ud = u[d];
        const double F_lo = 0.25 * (Ud[q - sc] + Ud[q]) * (uc[q - sd] + uc[q]);
        const double F_hi = 0.25 * (Ud[q - sc + sd] + Ud[q + sd]) * (uc[q] + uc[q + sd]);
        conv += (F_hi - F_lo) * ih[d];
        const double s_lo = (uc[q] - uc[q - sd]) * ih[d] + (ud[q] - ud[q - sc]) * ih[C];
        const double s_hi = (uc[q + sd] - uc[q]) * ih[d] + (ud[q + sd] - ud[q + sd - sc]) * ih[C];
        visc += (s_hi - s_lo) * ih[d];
      }
    }
    E[q] = CONVECTION ? -conv + nu * visc : nu * visc;
  });
}

}  // namespace

void GasSettings::validate() const {
  for (int d = 0; d < 3; ++d) {
    if (grid.cells[d] < 1)
      throw std::invalid_argument(std::string("gas: cells along ") + axis_name(d) + " must be >= 1");
    if (!(grid.box.length[d] > 0.0))
      throw std::invalid_argument(std::string("gas: length along ") + axis_name(d) + " must be > 0");
    if ((lo[d] == GasBoundary::periodic) != (hi[d] == GasBoundary::periodic))
      throw std::invalid_argument(std::string("gas: boundary along ") + axis_name(d) +
                                  " is periodic on both sides or on neither");
    if (grid.box.periodic[d] != (lo[d] == GasBoundary::periodic))
      throw std::invalid_argument(std::string("gas: box.periodic along ") + axis_name(d) +
                                  " disagrees with the boundary kinds");
    const bool bad_in = (lo[d] == GasBoundary::inflow && d != 0) || hi[d] == GasBoundary::inflow;
    const bool bad_out = (hi[d] == GasBoundary::outflow && d != 0) || lo[d] == GasBoundary::outflow;
    if (bad_in || bad_out)
      throw std::invalid_argument(
          "gas: inflow is allowed only at x = lo and outflow only at x = hi (the paper's axis "
          "convention: x vertical, gas entering at the bottom)");
    if (grid.cells[d] == 1 && lo[d] != GasBoundary::periodic)
      throw std::invalid_argument(std::string("gas: a single-cell direction (") + axis_name(d) +
                                  ") must be periodic");
  }
  if (grid.cells[0] < 2 || grid.cells[1] < 2)
    throw std::invalid_argument(
        "gas: at least 2 cells along x and y (a 2-D case has one cell along z)");
  if (!(density > 0.0)) throw std::invalid_argument("gas: density must be > 0");
  if (!(viscosity >= 0.0)) throw std::invalid_argument("gas: viscosity must be >= 0");
  if (sub_iterations < 1) throw std::invalid_argument("gas: sub_iterations must be >= 1");
  if (!(pressure_tolerance > 0.0 && pressure_tolerance < 1.0))
    throw std::invalid_argument("gas: pressure_tolerance must lie in (0, 1)");
  if (pressure_max_iterations < 1)
    throw std::invalid_argument("gas: pressure_max_iterations must be >= 1");
}

GasSolver::GasSolver(const GasSettings& settings, std::unique_ptr<GridBlock> block)
    : settings_(settings), block_(std::move(block)) {
  settings_.validate();
  if (!block_) block_ = std::make_unique<GridBlock>(settings_.grid.cells, settings_.grid.box.periodic);
  if (block_->global_cells() != settings_.grid.cells ||
      block_->decomposition().periodic != settings_.grid.box.periodic)
    throw std::invalid_argument("gas: the decomposition's cells or periodic flags differ from the grid's");
  layout_ = block_->layout();
  for (int d = 0; d < 3; ++d) h_[d] = settings_.grid.spacing(d);

  pressure_spec_.cells = settings_.grid.cells;
  for (int d = 0; d < 3; ++d) {
    pressure_spec_.spacing[d] = h_[d];
    // Every non-periodic boundary prescribes the normal velocity: homogeneous Neumann for phi.
    const PoissonBC bc = bounded(settings_, d) ? PoissonBC::neumann : PoissonBC::periodic;
    pressure_spec_.lo[d] = bc;
    pressure_spec_.hi[d] = bc;
    scalar_rules_.lo[d] = bounded(settings_, d) ? Halo::even : Halo::periodic;
    scalar_rules_.hi[d] = scalar_rules_.lo[d];
  }
  for (int c = 0; c < 3; ++c)
    for (int d = 0; d < 3; ++d) {
      if (d == c && bounded(settings_, d)) {
        velocity_rules_[c].lo[d] = Halo::keep;
        velocity_rules_[c].hi[d] = Halo::keep;
      } else {
        velocity_rules_[c].lo[d] = tangential_rule(settings_.lo[d]);
        velocity_rules_[c].hi[d] = tangential_rule(settings_.hi[d]);
      }
    }
  PressureMethod method = settings_.pressure_method;
  if (block_->several() && method == PressureMethod::multigrid)
    throw std::invalid_argument(
        "gas: pressure_solver 'multigrid' runs on one rank; several ranks take 'fft' (lateral cuts of a "
        "lateral-periodic box), 'hypre' or 'auto' (the first that applies)");
  if (method == PressureMethod::automatic && block_->several())
    method = rank_fft_applies() ? PressureMethod::fft : PressureMethod::hypre;
  if (method == PressureMethod::automatic)
    method = FftPoisson::supports(pressure_spec_) ? PressureMethod::fft : PressureMethod::multigrid;
  if (method == PressureMethod::hypre) {
    poisson_ = make_hypre();
  } else if (method == PressureMethod::fft && block_->several()) {
    poisson_ = make_rank_fft();
  } else if (method == PressureMethod::fft) {
    if (!FftPoisson::supports(pressure_spec_))
      throw std::invalid_argument(
          "gas: pressure_solver 'fft' needs periodic y and z and a bounded x; use 'multigrid'");
    auto fft = std::make_unique<FftPoisson>(pressure_spec_);
    fft->check_residual = true;
    poisson_ = std::move(fft);
  } else {
    poisson_ = std::make_unique<MultigridCG>(pressure_spec_);
  }
  poisson_->tolerance = settings_.pressure_tolerance;
  poisson_->max_iterations = settings_.pressure_max_iterations;

  const Layout& L = layout_;
  volume_fraction = Field(L, 1.0);
  volume_fraction_next = Field(L, 1.0);
  pressure = Field(L, 0.0);
  continuity_residual = Field(L, 0.0);
  phi_ = Field(L, 0.0);
  rhs_ = Field(L, 0.0);
  for (int c = 0; c < 3; ++c) {
    superficial_velocity[c] = Field(L, 0.0);
    velocity[c] = Field(L, 0.0);
    interphase_force[c] = Field(L, 0.0);
    interphase_coefficient[c] = Field(L, 0.0);
    eps_face_old_[c] = Field(L, 1.0);
    eps_face_new_[c] = Field(L, 1.0);
    U_old_[c] = Field(L, 0.0);
    terms_old_[c] = Field(L, 0.0);
    terms_[c] = Field(L, 0.0);
    stress_divergence[c] = Field(L, 0.0);
  }
  set_boundary_faces();
  refresh();
}

GasSolver::~GasSolver() = default;

void GasSolver::begin_inflow(double velocity) {
  set_inflow_velocity(velocity);
  set_boundary_faces();
  refresh();
}

bool GasSolver::rank_fft_applies() const {
#ifdef FLUIDBED_WITH_MPI
  return RankFftPoisson::supports(pressure_spec_, block_->decomposition());
#else
  return false;
#endif
}

std::unique_ptr<PoissonSolver> GasSolver::make_rank_fft() const {
#ifdef FLUIDBED_WITH_MPI
  const auto* ranks = dynamic_cast<const RankBlock*>(block_.get());
  if (ranks == nullptr || !rank_fft_applies())
    throw std::invalid_argument(
        "gas: pressure_solver 'fft' on several ranks needs periodic lateral directions cut only laterally "
        "(numerics.decomposition = [1, py, pz]) and at least as many x cells and lateral modes as ranks");
  return std::make_unique<RankFftPoisson>(pressure_spec_, ranks->decomposition(), ranks->rank(), ranks->comm());
#else
  throw std::invalid_argument("gas: a decomposition needs a build with MPI");
#endif
}

std::unique_ptr<PoissonSolver> GasSolver::make_hypre() const {
#if defined(FLUIDBED_WITH_MPI) && defined(FLUIDBED_WITH_HYPRE)
  const auto* ranks = dynamic_cast<const RankBlock*>(block_.get());
  if (ranks == nullptr)
    throw std::invalid_argument("gas: pressure_solver 'hypre' needs the grid's block over MPI (a decomposition and a communicator)");
  return std::make_unique<HyprePoisson>(pressure_spec_, ranks->decomposition(), ranks->rank(), ranks->comm());
#else
  throw std::invalid_argument("gas: pressure_solver 'hypre' needs a build with MPI and hypre (libhypre-dev)");
#endif
}

std::array<index_t, 3> GasSolver::face_shape(int c) const {
  std::array<index_t, 3> s = layout_.n;
  if (layout_.active(c) && block_->wall(c, true)) s[c] += 1;
  return s;
}

// eps on the faces normal to c: the mean of the two cells sharing the face (second order).
void GasSolver::face_fractions(const Field& eps, std::array<Field, 3>& out) {
  const Layout L = layout_;
  const double* e = eps.data();
  for (int c = 0; c < 3; ++c) {
    double* f = out[c].data();
    if (!L.active(c)) {
      interior_copy(L, e, f);
      continue;
    }
    const index_t sc = L.s[c];
    std::array<index_t, 3> ext = L.n;
    ext[c] += 1;  // faces 0..n_c, the last one in the ghost slot
    for_each_range(L, {0, 0, 0}, ext, [=](index_t q) { f[q] = 0.5 * (e[q - sc] + e[q]); });
  }
}

// u = U / eps_face on every face the stencils read, then the ghosts.
void GasSolver::interstitial(const std::array<Field, 3>& eps_face) {
  const Layout L = layout_;
  for (int c = 0; c < 3; ++c) {
    double* U = superficial_velocity[c].data();
    fill(U, velocity_rules_[c]);
    double* u = velocity[c].data();
    const double* f = eps_face[c].data();
    std::array<index_t, 3> ext = L.n;
    if (L.active(c)) ext[c] += 1;
    for_each_range(L, {0, 0, 0}, ext, [=](index_t q) { u[q] = U[q] / f[q]; });
    fill(u, velocity_rules_[c]);
  }
}

// -div(U u) + div(sigma)/rho on the solved faces of each component (Eqs. 2 and 4), second-order
// conservative fluxes: momentum flux at cell centres for the normal part, at edges for the
// cross part; sigma = mu (grad u + grad u^T) - 2/3 mu div(u) I.
void GasSolver::explicit_terms(std::array<Field, 3>& out) {
  const Layout L = layout_;
  const std::array<const double*, 3> U = {superficial_velocity[0].data(),
                                           superficial_velocity[1].data(),
                                           superficial_velocity[2].data()};
  const std::array<const double*, 3> u = {velocity[0].data(), velocity[1].data(),
                                           velocity[2].data()};
  const std::array<double, 3> ih = {1.0 / h_[0], 1.0 / h_[1], 1.0 / h_[2]};
  const double nu = settings_.viscosity / settings_.density;  // mu / rho
  const bool three_d = L.active(2);
  for (int c = 0; c < (three_d ? 3 : 2); ++c) {
    std::array<index_t, 3> begin{0, 0, 0};
    begin[c] = first_solved(c);
    double* E = out[c].data();
    if (three_d) {
      if (c == 0) explicit_kernel<0, 3>(L, U, u, ih, nu, E, begin, L.n);
      if (c == 1) explicit_kernel<1, 3>(L, U, u, ih, nu, E, begin, L.n);
      if (c == 2) explicit_kernel<2, 3>(L, U, u, ih, nu, E, begin, L.n);
    } else {
      if (c == 0) explicit_kernel<0, 2>(L, U, u, ih, nu, E, begin, L.n);
      if (c == 1) explicit_kernel<1, 2>(L, U, u, ih, nu, E, begin, L.n);
    }
  }
}

// div(tau) = -grad p + div(sigma) on the solved faces [N/m^3], from u at t^{n+1} and p at
// t^{n+1/2}: what a particle of volume V_p feels as V_p div(tau) (Eq. 10).
void GasSolver::compute_stress_divergence() {
  const Layout L = layout_;
  fill(pressure.data(), scalar_rules_);
  const std::array<const double*, 3> U = {superficial_velocity[0].data(),
                                           superficial_velocity[1].data(),
                                           superficial_velocity[2].data()};
  const std::array<const double*, 3> u = {velocity[0].data(), velocity[1].data(),
                                           velocity[2].data()};
  const std::array<double, 3> ih = {1.0 / h_[0], 1.0 / h_[1], 1.0 / h_[2]};
  const double mu = settings_.viscosity;
  const bool three_d = L.active(2);
  const double* p = pressure.data();
  for (int c = 0; c < (three_d ? 3 : 2); ++c) {
    std::array<index_t, 3> begin{0, 0, 0};
    begin[c] = first_solved(c);
    double* E = stress_divergence[c].data();
    if (three_d) {
      if (c == 0) explicit_kernel<0, 3, false>(L, U, u, ih, mu, E, begin, L.n);
      if (c == 1) explicit_kernel<1, 3, false>(L, U, u, ih, mu, E, begin, L.n);
      if (c == 2) explicit_kernel<2, 3, false>(L, U, u, ih, mu, E, begin, L.n);
    } else {
      if (c == 0) explicit_kernel<0, 2, false>(L, U, u, ih, mu, E, begin, L.n);
      if (c == 1) explicit_kernel<1, 2, false>(L, U, u, ih, mu, E, begin, L.n);
    }
    const index_t sc = L.s[c];
    const double ihc = ih[c];
    for_each_range(L, begin, L.n, [=](index_t q) { E[q] -= (p[q] - p[q - sc]) * ihc; });
  }
  // The faces across a rank seam, which the interpolation to particles near it reads.
  if (block_->several()) {
    HaloRules neighbours_only;
    for (int d = 0; d < 3; ++d) neighbours_only.lo[d] = neighbours_only.hi[d] = Halo::keep;
    for (int c = 0; c < 3; ++c) fill(stress_divergence[c].data(), neighbours_only);
  }
}

// Normal superficial velocity on the boundary faces: U_in at the inflow, zero on walls; the
// outflow is set in step().
void GasSolver::set_boundary_faces() {
  const Layout L = layout_;
  for (int c = 0; c < 3; ++c) {
    if (!L.active(c) || !bounded(settings_, c)) continue;
    double* U = superficial_velocity[c].data();
    std::array<index_t, 3> ext = L.n;
    ext[c] = 1;
    const index_t shift = L.n[c] * L.s[c];
    const double lo_value =
        settings_.lo[c] == GasBoundary::inflow ? settings_.inflow_velocity : 0.0;
    const bool lo_side = block_->wall(c, false);
    const bool hi_wall = settings_.hi[c] != GasBoundary::outflow && block_->wall(c, true);
    for_each_cell(ext[0], ext[1], ext[2], [=](index_t i, index_t j, index_t k) {
      const index_t q = L.at(i, j, k);
      if (lo_side) U[q] = lo_value;
      if (hi_wall) U[q + shift] = 0.0;
    });
  }
}

double GasSolver::velocity_scale() const {
  double m = std::abs(settings_.inflow_velocity);
  for (int c = 0; c < 3; ++c) {
    const double* U = superficial_velocity[c].data();
    m = std::max(m, reduce_max(layout_.size, [=](index_t q) { return std::abs(U[q]); }));
  }
  return block_->max_all(m);
}

// Factors of the tridiagonal systems (1 - r d^2) x = y, r = dt nu / (2 h_d^2), along direction
// d for the faces of component c: the unknowns are the solved faces; a bounded tangential
// direction takes the ghost rule of the velocity (odd: -r, even: +r on the end diagonals), a
// bounded normal direction keeps its boundary faces fixed, a periodic direction is cyclic
// (Sherman-Morrison with a line-independent correction vector). Constant coefficients, so one
// factorisation serves every line.
void GasSolver::build_implicit(double dt) {
  if (dt == implicit_dt_) return;
  implicit_dt_ = dt;
  const double nu = settings_.viscosity / settings_.density;
  for (int c = 0; c < 3; ++c)
    for (int d = 0; d < 3; ++d) {
      LineFactors& f = implicit_[c][d];
      f = LineFactors{};
      if (!layout_.active(c) || !layout_.active(d) || nu == 0.0) continue;
      const index_t n = block_->global_cells()[d];  // whole lines, also on a cut direction
      const double r = dt * nu / (2.0 * h_[d] * h_[d]);
      const double a = -r, b = 1.0 + 2.0 * r;
      std::vector<double> diag;
      if (!bounded(settings_, d)) {
        if (n < 3) continue;  // a 2-cell periodic line couples a cell to itself twice: explicit
        f.cyclic = true;
        f.first = 0;
        f.n = n;
        const double gamma = -b;
        diag.assign(static_cast<std::size_t>(n), b);
        diag[0] -= gamma;
        diag[n - 1] -= a * a / gamma;
        f.ratio = a / gamma;
      } else if (d == c) {
        f.first = 1;
        f.n = n - 1;
        diag.assign(static_cast<std::size_t>(f.n), b);
      } else {
        f.first = 0;
        f.n = n;
        diag.assign(static_cast<std::size_t>(n), b);
        auto end = [&](GasBoundary kind) {
          return tangential_rule(kind) == Halo::odd ? r : -r;  // ghost = -/+ inside
        };
        diag[0] += end(settings_.lo[d]);
        diag[n - 1] += end(settings_.hi[d]);
      }
      if (f.n < 1) continue;
      f.a = a;
      f.cprime.assign(static_cast<std::size_t>(f.n), 0.0);
      f.inv_denominator.assign(static_cast<std::size_t>(f.n), 0.0);
      double c_prev = 0.0;
      for (index_t i = 0; i < f.n; ++i) {
        const double denom = diag[i] - (i > 0 ? a * c_prev : 0.0);
        f.inv_denominator[i] = 1.0 / denom;
        f.cprime[i] = (i < f.n - 1 ? a : 0.0) / denom;
        c_prev = f.cprime[i];
      }
      if (f.cyclic) {  // z = B^{-1} (gamma, 0, ..., 0, a)
        f.z.assign(static_cast<std::size_t>(n), 0.0);
        f.z[0] = -b;
        f.z[n - 1] = a;
        f.z[0] *= f.inv_denominator[0];
        for (index_t i = 1; i < n; ++i) f.z[i] = (f.z[i] - a * f.z[i - 1]) * f.inv_denominator[i];
        for (index_t i = n - 2; i >= 0; --i) f.z[i] -= f.cprime[i] * f.z[i + 1];
        f.correction = 1.0 / (1.0 + f.z[0] + f.ratio * f.z[n - 1]);
      }
      f.active = true;
    }
}

// The lines of a cut direction d, solved whole: the rank's share is gathered from the blocks
// along d, swept with the same operations as implicit_solve's one-rank loop, and scattered back.
void GasSolver::whole_line_solve(const LineFactors& f, int d, double* x, const std::array<index_t, 3>& begin,
                                 const std::array<index_t, 3>& count) {
  block_->gather_lines(x, d, begin, count, lines_);
  if (lines_.length != f.n)
    throw std::logic_error("gas: the joined lines along " + std::string(axis_name(d)) + " have " +
                           std::to_string(lines_.length) + " unknowns, the factors " + std::to_string(f.n));
  const index_t n = f.n;
  const double off = f.a, ratio = f.ratio, correction = f.correction;
  const bool cyclic = f.cyclic;
  const double* cp = f.cprime.data();
  const double* inv = f.inv_denominator.data();
  const double* z = f.z.data();
  double* values = lines_.values.data();
  for_each_run(lines_.lines, n, [=](index_t line) {
    double* v = values + line * n;
    v[0] *= inv[0];
    for (index_t i = 1; i < n; ++i) v[i] = (v[i] - off * v[i - 1]) * inv[i];
    for (index_t i = n - 2; i >= 0; --i) v[i] -= cp[i] * v[i + 1];
    if (cyclic) {
      const double s = (v[0] + ratio * v[n - 1]) * correction;
      for (index_t i = 0; i < n; ++i) v[i] -= s * z[i];
    }
  });
  block_->scatter_lines(x, d, begin, count, lines_);
}

// In place x <- A_d^{-1} x along every line of direction d through the solved faces of c.
void GasSolver::implicit_solve(int c, int d, double* x) {
  const LineFactors& f = implicit_[c][d];
  if (!f.active) return;
  const Layout L = layout_;
  std::array<index_t, 3> begin{0, 0, 0}, count = L.n;
  begin[c] = first_solved(c);
  count[c] = L.n[c] - begin[c];
  if (block_->cut(d)) {
    whole_line_solve(f, d, x, begin, count);
    return;
  }
  const int a = (d + 1) % 3, b = (d + 2) % 3;
  const index_t na = count[a], nb = count[b], sd = L.s[d], n = f.n, first = f.first;
  const index_t ba = begin[a], bb = begin[b], sa = L.s[a], sb = L.s[b];
  const double off = f.a, ratio = f.ratio, correction = f.correction;
  const bool cyclic = f.cyclic;
  const double* cp = f.cprime.data();
  const double* inv = f.inv_denominator.data();
  const double* z = f.z.data();
  const int inner = L.n[2] > 1 ? 2 : 1;  // the contiguous direction (stride 1)
  if (d == inner || (a != inner && b != inner)) {
    // Each line's recurrences wait on their last value: a group of lines is swept together, so
    // that the core overlaps their independent chains (the same operations on every line).
    constexpr index_t group = 8;
    const index_t lines = na * nb;
    for_each_run((lines + group - 1) / group, n * group, [=](index_t task) {
      const index_t first_line = task * group, w = std::min<index_t>(group, lines - first_line);
      double* v[group];
      for (index_t l = 0; l < w; ++l) {
        const index_t line = first_line + l;
        v[l] = x + L.offset + (ba + line / nb) * sa + (bb + line % nb) * sb + first * sd;
      }
      for (index_t l = 0; l < w; ++l) v[l][0] *= inv[0];
      for (index_t i = 1; i < n; ++i)
        for (index_t l = 0; l < w; ++l) v[l][i * sd] = (v[l][i * sd] - off * v[l][(i - 1) * sd]) * inv[i];
      for (index_t i = n - 2; i >= 0; --i)
        for (index_t l = 0; l < w; ++l) v[l][i * sd] -= cp[i] * v[l][(i + 1) * sd];
      if (cyclic)
        for (index_t l = 0; l < w; ++l) {
          const double s = (v[l][0] + ratio * v[l][(n - 1) * sd]) * correction;
          for (index_t i = 0; i < n; ++i) v[l][i * sd] -= s * z[i];
        }
    });
    return;
  }
  // Lines across the contiguous direction: sweep a block of neighbouring lines together so that
  // the innermost loop has unit stride.
  const int m = inner, o = a == inner ? b : a;
  const index_t nm = count[m], bm = begin[m], no = count[o], bo = begin[o], so = L.s[o];
  constexpr index_t width = 32;
  const index_t blocks = (nm + width - 1) / width;
  for_each_run(no * blocks, n * width, [=](index_t task) {
    const index_t m0 = bm + (task % blocks) * width;
    const index_t w = std::min<index_t>(width, bm + nm - m0);
    double* v = x + L.offset + (bo + task / blocks) * so + m0 + first * sd;
    for (index_t l = 0; l < w; ++l) v[l] *= inv[0];
    for (index_t i = 1; i < n; ++i)
      for (index_t l = 0; l < w; ++l)
        v[i * sd + l] = (v[i * sd + l] - off * v[(i - 1) * sd + l]) * inv[i];
    for (index_t i = n - 2; i >= 0; --i)
      for (index_t l = 0; l < w; ++l) v[i * sd + l] -= cp[i] * v[(i + 1) * sd + l];
    if (cyclic) {
      for (index_t l = 0; l < w; ++l) {
        const double s = (v[l] + ratio * v[(n - 1) * sd + l]) * correction;
        for (index_t i = 0; i < n; ++i) v[i * sd + l] -= s * z[i];
      }
    }
  });
}

void GasSolver::refresh() {
  fill(volume_fraction.data(), scalar_rules_);
  fill(volume_fraction_next.data(), scalar_rules_);
  fill(pressure.data(), scalar_rules_);
  face_fractions(volume_fraction, eps_face_new_);
  interstitial(eps_face_new_);
}

void GasSolver::step(double dt) {
  if (!(dt > 0.0)) throw std::invalid_argument("gas: time step must be > 0");
  const Layout L = layout_;
  const double rho = settings_.density;
  const std::array<bool, 3> act = {L.active(0), L.active(1), L.active(2)};
  const double cell_volume = h_[0] * h_[1] * h_[2];
  const double face_area = h_[1] * h_[2];
  const auto& cells = block_->global_cells();
  const double column_cells = static_cast<double>(cells[1] * cells[2]);
  const double column_area = face_area * column_cells;

  fill(volume_fraction.data(), scalar_rules_);
  fill(volume_fraction_next.data(), scalar_rules_);
  fill(pressure.data(), scalar_rules_);
  face_fractions(volume_fraction, eps_face_old_);
  face_fractions(volume_fraction_next, eps_face_new_);
  set_boundary_faces();

  // Terms at t^n, and the state at t^n.
  interstitial(eps_face_old_);
  explicit_terms(terms_old_);
  for (int c = 0; c < 3; ++c) {
    const double* U = superficial_velocity[c].data();
    double* U0 = U_old_[c].data();
    for_each(L.size, [=](index_t q) { U0[q] = U[q]; });
  }

  const double* eps0 = volume_fraction.data();
  const double* eps1 = volume_fraction_next.data();
  // Eq. 1 integrated over the box: what the outflow must carry.
  storage_rate =
      block_->sum_all(interior_sum_q(L, [=](index_t q) { return (eps1[q] - eps0[q]) / dt; })) * cell_volume;
  const bool has_outflow = settings_.hi[0] == GasBoundary::outflow;
  const bool holds_outflow = has_outflow && block_->wall(0, true);  // the block under the top face
  const bool has_inflow = settings_.lo[0] == GasBoundary::inflow;
  inflow_rate = has_inflow ? settings_.inflow_velocity * column_area : 0.0;

  // Convection speed of the outflow condition dU/dt + u_c dU/dx = 0: the mean interstitial
  // outflow velocity at t^n, never negative.
  double u_convect = 0.0;
  if (has_outflow) {
    const double* u0 = velocity[0].data();
    const index_t top = L.n[0];
    const double local = holds_outflow ? interior_sum(Layout::of({1, L.n[1], L.n[2]}),
                                                      [=](index_t, index_t j, index_t k) {
                                                        return u0[L.at(top, j, k)];
                                                      })
                                       : 0.0;
    u_convect = std::max(block_->sum_all(local) / column_cells, 0.0);
  }

  last_reports.clear();
  const auto g = settings_.gravity;
  for (int it = 0; it < settings_.sub_iterations; ++it) {
    interstitial(eps_face_new_);
    explicit_terms(terms_);

    // Convective outflow (Crank-Nicolson in time, one-sided in space), then the uniform shift
    // that makes the outflow carry inflow minus storage exactly (global mass conservation).
    if (has_outflow) {
      double* U = superficial_velocity[0].data();
      const double* U0 = U_old_[0].data();
      const index_t top = L.n[0], sx = L.s[0];
      const double cfl = dt * u_convect / h_[0];
      double carried = 0.0;
      if (holds_outflow) {
        for_each_cell(1, L.n[1], L.n[2], [=](index_t, index_t j, index_t k) {
          const index_t q = L.at(top, j, k);
          U[q] = U0[q] - cfl * 0.5 * ((U0[q] - U0[q - sx]) + (U[q] - U[q - sx]));
        });
        carried = interior_sum(Layout::of({1, L.n[1], L.n[2]}), [=](index_t, index_t j, index_t k) {
                    return U[L.at(top, j, k)];
                  });
      }
      carried = block_->sum_all(carried) * face_area;
      const double shift = (inflow_rate - storage_rate - carried) / column_area;
      if (holds_outflow)
        for_each_cell(1, L.n[1], L.n[2],
                      [=](index_t, index_t j, index_t k) { U[L.at(top, j, k)] += shift; });
    }

    // Predictor. Residual of the Crank-Nicolson equation at the iterate U^k:
    //   R = U^n - U^k + dt [ (E^n + E^k)/2 + eps^{n+1/2} g - F/rho - grad(p^k)/rho ],
    // then U* = U^k + A^{-1} R with A the approximate Jacobian: the identity (explicit) or the
    // factorised viscous operator prod_d (1 - dt/2 nu d^2/dx_d^2) (semi-implicit, Pierce & Moin).
    const double* p = pressure.data();
    if (settings_.implicit_viscous) build_implicit(dt);
    for (int c = 0; c < 3; ++c) {
      if (!act[c]) continue;
      double* U = superficial_velocity[c].data();
      const double* U0 = U_old_[c].data();
      const double* E0 = terms_old_[c].data();
      double* E1 = terms_[c].data();  // overwritten with R
      const double* f0 = eps_face_old_[c].data();
      const double* f1 = eps_face_new_[c].data();
      const double* F = interphase_force[c].data();
      const double* K = interphase_coefficient[c].data();
      const double gc = g[c];
      const index_t sc = L.s[c];
      const double ihc = 1.0 / h_[c];
      std::array<index_t, 3> lo{0, 0, 0};
      lo[c] = first_solved(c);
      for_each_range(L, lo, L.n, [=](index_t q) {
        const double eps_mid = 0.5 * (f0[q] + f1[q]);
        E1[q] = U0[q] - U[q] +
                dt * (0.5 * (E0[q] + E1[q]) + eps_mid * gc - (F[q] + K[q] * U[q] / f1[q]) / rho -
                      (p[q] - p[q - sc]) * ihc / rho);
      });
      if (settings_.implicit_viscous)
        for (int d = 0; d < 3; ++d) implicit_solve(c, d, E1);
      // The implicit exchange term enters the approximate Jacobian as its diagonal.
      for_each_range(L, lo, L.n, [=](index_t q) { U[q] += E1[q] / (1.0 + dt * K[q] / (rho * f1[q])); });
    }

    // Pressure increment: lap(phi) = rho/dt (div U* + (eps^{n+1} - eps^n)/dt)   (Eq. 1).
    for (int c = 0; c < 3; ++c) fill(superficial_velocity[c].data(), velocity_rules_[c]);
    {
      const std::array<const double*, 3> U = {superficial_velocity[0].data(),
                                               superficial_velocity[1].data(),
                                               superficial_velocity[2].data()};
      const std::array<double, 3> ih = {1.0 / h_[0], 1.0 / h_[1], 1.0 / h_[2]};
      double* r = rhs_.data();
      const double scale = rho / dt;
      const std::array<index_t, 3> s = L.s;
      const int nd = act[2] ? 3 : 2;
      for_each_range(L, {0, 0, 0}, L.n, [=](index_t q) {
        double div = 0.0;
        for (int d = 0; d < nd; ++d) div += (U[d][q + s[d]] - U[d][q]) * ih[d];
        r[q] = scale * (div + (eps1[q] - eps0[q]) / dt);
      });
    }
    // The residual is asked to reach the tolerance relative to ||rhs||, or 1e-4 of it relative
    // to the scale rho/dt * U/h * sqrt(N) of a flow of this speed, whichever is larger, so that
    // an already nearly divergence-free predictor (later sub-iterations) does not chase
    // round-off.
    double hmin = h_[0];
    for (int d = 1; d < 3; ++d)
      if (act[d]) hmin = std::min(hmin, h_[d]);
    poisson_->absolute_tolerance = 1e-4 * settings_.pressure_tolerance * rho / dt *
                                   (velocity_scale() / hmin) *
                                   std::sqrt(static_cast<double>(block_->global_interior_count()));
    phi_.fill(0.0);
    last_reports.push_back(poisson_->solve(rhs_.data(), phi_.data()));
    double* phi = phi_.data();
    fill(phi, scalar_rules_);

    // Correction U = U* - dt/rho grad(phi), and p^{k+1} = p^k + phi.
    for (int c = 0; c < 3; ++c) {
      if (!act[c]) continue;
      double* U = superficial_velocity[c].data();
      const index_t sc = L.s[c];
      const double factor = dt / (rho * h_[c]);
      std::array<index_t, 3> lo{0, 0, 0};
      lo[c] = first_solved(c);
      for_each_range(L, lo, L.n, [=](index_t q) {
        U[q] -= factor * (phi[q] - phi[q - sc]);
      });
    }
    double* pw = pressure.data();
    for_each_range(L, {0, 0, 0}, L.n, [=](index_t q) { pw[q] += phi[q]; });
    fill(pw, scalar_rules_);
  }

  // Discrete Eq. 1 as it now holds, and the fluxes through the ends of the column.
  {
    for (int c = 0; c < 3; ++c) fill(superficial_velocity[c].data(), velocity_rules_[c]);
    const std::array<const double*, 3> U = {superficial_velocity[0].data(),
                                             superficial_velocity[1].data(),
                                             superficial_velocity[2].data()};
    const std::array<double, 3> ih = {1.0 / h_[0], 1.0 / h_[1], 1.0 / h_[2]};
    double* res = continuity_residual.data();
    const std::array<index_t, 3> s = L.s;
    const int nd = act[2] ? 3 : 2;
    for_each_range(L, {0, 0, 0}, L.n, [=](index_t q) {
      double div = 0.0;
      for (int d = 0; d < nd; ++d) div += (U[d][q + s[d]] - U[d][q]) * ih[d];
      res[q] = (eps1[q] - eps0[q]) / dt + div;
    });
    if (has_outflow) {
      const double* Ux = U[0];
      const index_t top = L.n[0];
      const double local = holds_outflow ? interior_sum(Layout::of({1, L.n[1], L.n[2]}),
                                                        [=](index_t, index_t j, index_t k) {
                                                          return Ux[L.at(top, j, k)];
                                                        })
                                         : 0.0;
      outflow_rate = block_->sum_all(local) * face_area;
    } else {
      outflow_rate = 0.0;
    }
  }

  interior_copy(L, volume_fraction_next.data(), volume_fraction.data());
  fill(volume_fraction.data(), scalar_rules_);
  interstitial(eps_face_new_);
  time += dt;
  ++step_count;
}

void GasSolver::cell_velocity(double* out) const {
  const Layout L = layout_;
  const std::array<const double*, 3> u = {velocity[0].data(), velocity[1].data(),
                                           velocity[2].data()};
  const std::array<bool, 3> act = {L.active(0), L.active(1), L.active(2)};
  const index_t n1 = L.n[1], n2 = L.n[2];
  for_each_cell(L.n[0], L.n[1], L.n[2], [=](index_t i, index_t j, index_t k) {
    const index_t q = L.at(i, j, k);
    double* o = out + ((i * n1 + j) * n2 + k) * 3;
    for (int c = 0; c < 3; ++c) o[c] = act[c] ? 0.5 * (u[c][q] + u[c][q + L.s[c]]) : u[c][q];
  });
}

}  // namespace fluidbed
