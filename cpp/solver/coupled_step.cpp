#include "solver/coupled_step.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "core/reduce.hpp"
#include "coupling/fluid_force.hpp"
#include "coupling/gas_sampling.hpp"

namespace fluidbed {

CoupledStep::CoupledStep(GasSolver& gas, DemSolver& particles, const Mollifier& mollifier,
                         const CoupledSettings& settings)
    : gas_(gas), particles_(particles), mollifier_(mollifier, gas.block()), settings_(settings) {
  if (settings_.substeps < 1) throw std::invalid_argument("substeps must be at least 1");
  control_.nominal = settings_.substeps;
  // A ramp starts from the inflow of the particles' time (0 at t = 0), on the boundary faces too.
  inlet_velocity_ = gas.settings().inflow_velocity;
  if (settings_.inlet_ramp_time > 0.0) gas.begin_inflow(settings_.inflow_at(particles.time, inlet_velocity_));
  control_.limit = settings_.gas_cfl_limit;
  ghosted_ = Field(gas.layout(), 0.0);
  ParticleStore& p = particles_.particles();
  if (settings_.polydisperse) {
    solid_volume_ = Field(gas.layout(), 0.0);
    solid_surface_ = Field(gas.layout(), 0.0);
    p.fluid.polydisperse = true;
    p.enable_fluid();
  }
  if (!p.has_fluid()) p.enable_fluid();
}

void CoupledStep::set_substeps(int substeps) {
  if (substeps < 1) throw std::invalid_argument("substeps must be at least 1, got " + std::to_string(substeps));
  settings_.substeps = substeps;
}

void CoupledStep::step(bool append) {
  if (!health().ok()) return;
  double t = omp_get_wtime();
  auto lap = [&](int part) {
    const double now = omp_get_wtime();
    seconds[static_cast<std::size_t>(part)] += now - t;
    t = now;
  };
  gas_.compute_stress_divergence();
  ParticleStore& p = particles_.particles();
  sample_gas(gas_, p);
  if (settings_.polydisperse) {
    if (!sauter_current_) refresh_sauter_fields();
    sample_mean_diameter(gas_, solid_volume_, solid_surface_, p);
  }
  lap(0);
  double* exchange = p.fluid.exchange_force.data();
  double* coefficient = p.fluid.drag_coefficient.data();
  for_each(static_cast<index_t>(p.fluid.exchange_force.size()), [=](index_t q) { exchange[q] = 0.0; });
  for_each(static_cast<index_t>(p.fluid.drag_coefficient.size()), [=](index_t q) { coefficient[q] = 0.0; });
  if (settings_.frozen_drag) {
    const FrozenFluidForce force = FrozenFluidForce::of(p, settings_.drag);
    force.freeze(p.velocity.data());
    particles_.advance_with(settings_.substeps, force, append);
  } else {
    particles_.advance_with(settings_.substeps, FluidForce::of(p, settings_.drag), append);
  }
  lap(1);
  if (!particles_.health().ok()) return;
  sauter_current_ = false;
  exchange_to_gas();
  lap(2);
  // the inflow of t^{n+1}: the gas step sets its boundary faces and its outflow from it
  if (settings_.inlet_ramp_time > 0.0) gas_.set_inflow_velocity(settings_.inflow_at(particles_.time, inlet_velocity_));
  gas_.step(settings_.substeps * particles_.settings().time_step);
  lap(3);
  check_gas();
}

// The sums the gas step takes anyway: the pressure equation's right-hand side (div U* and the
// change of eps_f over every cell) and its residual (the pressure), the stored volume (eps_f^{n+1})
// and the outflow. Any non-finite cell makes one of them non-finite.
void CoupledStep::check_gas() {
  double worst = 0.0;
  for (const SolveReport& r : gas_.last_reports)
    for (double v : {r.rhs_norm, r.relative_residual})
      if (!std::isfinite(v)) worst = v;
  for (double v : {gas_.storage_rate, gas_.outflow_rate})
    if (!std::isfinite(v)) worst = v;
  if (!std::isfinite(worst)) gas_health_.fail(HealthIssue::gas_not_finite, particles_.step, worst);
}

namespace {
struct ExchangeSums {
  double exchange[3] = {0, 0, 0}, explicit_part[3] = {0, 0, 0}, coefficient = 0;
  void merge(const ExchangeSums& o) {
    for (int d = 0; d < 3; ++d) {
      exchange[d] += o.exchange[d];
      explicit_part[d] += o.explicit_part[d];
    }
    coefficient += o.coefficient;
  }
};
}  // namespace

// f_p = S_p + beta_p u_f: the gas takes S_p explicitly and beta_p u_f implicitly, with its own
// new velocity (stable when the gas step exceeds the drag relaxation time).
void CoupledStep::exchange_to_gas() {
  ParticleStore& p = particles_.particles();
  const index_t n = p.count;
  // Deposited: the solid volume, beta, the explicit force along each solved direction (a 2-D
  // gas never solves z, whose force it would not read) and, polydisperse, the surface.
  const int forces = gas_.layout().active(2) ? 3 : 2;
  const int surface_row = 2 + forces;
  const int components = surface_row + (settings_.polydisperse ? 1 : 0);
  quantity_.resize(static_cast<std::size_t>(components * n));
  double* q = quantity_.data();
  const double* exchange = p.fluid.exchange_force.data();
  const double* beta_sum = p.fluid.drag_coefficient.data();
  const double* u_f = p.fluid.velocity.data();
  const double* radius = p.radius.data();
  const CoupledSettings settings = settings_;
  const std::uint8_t* ghost = p.ghost.empty() ? nullptr : p.ghost.data();
  const auto sums = for_each_reduce<ExchangeSums>(n, [=](index_t i, ExchangeSums& acc) {
    const double beta = beta_sum[i] / settings.substeps;
    if (ghost != nullptr && ghost[i]) {  // its owner counts and deposits it
      for (int k = 0; k < components; ++k) q[k * n + i] = 0.0;
      return;
    }
    q[i] = 4.0 / 3.0 * M_PI * radius[i] * radius[i] * radius[i];  // solid volume
    if (components > surface_row) q[surface_row * n + i] = 2.0 / 3.0 * M_PI * radius[i] * radius[i];  // pi d^2 / 6
    q[n + i] = beta;
    acc.coefficient += beta;
    for (int d = 0; d < 3; ++d) {
      const double f = exchange[d * n + i] / settings.substeps;
      const double s = f - beta * u_f[d * n + i];
      if (d < forces) q[(2 + d) * n + i] = s;
      acc.exchange[d] += f;
      acc.explicit_part[d] += s;
    }
  });
  const GridBlock& block = gas_.block();
  for (int d = 0; d < 3; ++d) {
    exchange_total[static_cast<std::size_t>(d)] = block.sum_all(sums.exchange[d]);
    explicit_total[static_cast<std::size_t>(d)] = block.sum_all(sums.explicit_part[d]);
  }
  coefficient_total = block.sum_all(sums.coefficient);
  if (!settings_.two_way) {
    if (settings_.polydisperse) refresh_sauter_fields();
    return;
  }

  const Layout& L = gas_.volume_fraction_next.layout;
  const index_t cells = L.interior_count();
  fields_.resize(static_cast<std::size_t>(components * cells));
  mollifier_.scatter(components, n, p.position.data(), n, q, nullptr, fields_.data());
  if (components > surface_row) keep_sauter_fields(fields_.data(), fields_.data() + surface_row * cells);
  eps_.resize(static_cast<std::size_t>(cells));
  for (index_t c = 0; c < cells; ++c) eps_[static_cast<std::size_t>(c)] = 1.0 - fields_[static_cast<std::size_t>(c)];
  bound_volume_fraction(eps_);
  double* eps_next = gas_.volume_fraction_next.data();
  const double* eps = eps_.data();
  const index_t n1 = L.n[1], n2 = L.n[2];
  for_each_cell(L.n[0], n1, n2, [=](index_t i, index_t j, index_t k) {
    eps_next[L.at(i, j, k)] = eps[(i * n1 + j) * n2 + k];
  });
  to_ghosted(fields_.data() + cells, ghosted_);  // the drag coefficient, moved to every component's faces
  for (int c = 0; c < 3; ++c) ghosted_to_faces(gas_.interphase_coefficient[static_cast<std::size_t>(c)], c);
  for (int c = 0; c < forces; ++c) {  // a 2-D gas's z force stays zero
    to_ghosted(fields_.data() + (2 + c) * cells, ghosted_);
    ghosted_to_faces(gas_.interphase_force[static_cast<std::size_t>(c)], c);
  }
}

void CoupledStep::bound_volume_fraction(std::vector<double>& eps) {
  const double floor = settings_.volume_fraction_floor;
  for (double& e : eps)
    if (e < floor) {
      e = floor;
      ++floor_hits;
    }
}

// A cell field (k fastest over the block's cells) into the ghosted scratch, its ghosts filled
// across periodic sides and rank seams (the wall sides' ghosts are never read).
void CoupledStep::keep_sauter_fields(const double* volume, const double* surface) {
  to_ghosted(volume, solid_volume_);
  to_ghosted(surface, solid_surface_);
  sauter_current_ = true;
}

void CoupledStep::refresh_sauter_fields() {
  const ParticleStore& p = particles_.particles();
  const index_t n = p.count;
  const index_t cells = gas_.layout().interior_count();
  std::vector<double> moments(static_cast<std::size_t>(2 * n));
  for (index_t i = 0; i < n; ++i) {
    const double r = p.radius[static_cast<std::size_t>(i)];
    moments[static_cast<std::size_t>(i)] = 4.0 / 3.0 * M_PI * r * r * r;
    moments[static_cast<std::size_t>(n + i)] = 2.0 / 3.0 * M_PI * r * r;
  }
  std::vector<double> fields(static_cast<std::size_t>(2 * cells));
  const std::uint8_t* ghost = p.ghost.empty() ? nullptr : p.ghost.data();
  mollifier_.scatter(1, n, p.position.data(), n, moments.data(), ghost, fields.data());
  mollifier_.scatter(1, n, p.position.data(), n, moments.data() + n, ghost, fields.data() + cells);
  keep_sauter_fields(fields.data(), fields.data() + cells);
}

void CoupledStep::to_ghosted(const double* cells, Field& target) {
  const Layout L = target.layout;
  double* ghosted = target.data();
  const index_t n1 = L.n[1], n2 = L.n[2];
  for_each_cell(L.n[0], n1, n2, [=](index_t i, index_t j, index_t k) {
    ghosted[L.at(i, j, k)] = cells[(i * n1 + j) * n2 + k];
  });
  HaloRules periodic;
  for (int d = 0; d < 3; ++d)
    if (!gas_.settings().grid.box.periodic[d]) periodic.lo[d] = periodic.hi[d] = Halo::keep;
  gas_.block().fill(ghosted, periodic);
}

// Face values of the ghosted cell-centred force density along `component`, conserving the total.
// Periodic: face i (low side of cell i) gets the mean of cells i-1 and i (across a rank seam,
// cell i-1 is the neighbour's, in the ghost layer). Bounded: the boundary faces carry nothing
// (their velocity is set by the boundary condition) and the outer halves of the first and last
// cells go to the nearest interior face.
void CoupledStep::ghosted_to_faces(Field& faces, int component) const {
  const GridBlock& block = gas_.block();
  const Layout L = faces.layout;
  const int c = component;
  const double* ghosted = ghosted_.data();
  const auto shape = gas_.face_shape(c);
  const bool wall_lo = block.wall(c, false), wall_hi = block.wall(c, true);
  const index_t n = L.n[c], sc = L.s[c];
  double* out = faces.data();
  for_each_cell(shape[0], shape[1], shape[2], [=](index_t i, index_t j, index_t k) {
    const index_t face = c == 0 ? i : (c == 1 ? j : k);
    const index_t q = L.at(i, j, k);
    double value = 0.0;
    if ((face > 0 || !wall_lo) && (face < n || !wall_hi)) {
      value = 0.5 * (ghosted[q] + ghosted[q - sc]);
      if (wall_lo && face == 1) value += 0.5 * ghosted[q - sc];
      if (wall_hi && face == n - 1) value += 0.5 * ghosted[q];
    }
    out[q] = value;
  });
}

std::vector<double> CoupledStep::gas_fraction(const double* volume) {
  const ParticleStore& p = particles_.particles();
  const index_t n = p.count;
  const index_t cells = gas_.layout().interior_count();
  std::vector<double> eps(static_cast<std::size_t>(cells), 1.0);
  if (!settings_.two_way) return eps;
  mollifier_.scatter(1, n, p.position.data(), n, volume, p.ghost.empty() ? nullptr : p.ghost.data(),
                     eps.data());
  for (double& e : eps) e = 1.0 - e;
  bound_volume_fraction(eps);
  return eps;
}

}  // namespace fluidbed
