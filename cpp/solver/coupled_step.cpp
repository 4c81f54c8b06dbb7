#include "solver/coupled_step.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>

#include "core/reduce.hpp"
#include "coupling/fluid_force.hpp"
#include "coupling/gas_sampling.hpp"

namespace fluidbed {

CoupledStep::CoupledStep(GasSolver& gas, DemSolver& particles, const Mollifier& mollifier,
                         const CoupledSettings& settings)
    : gas_(gas), particles_(particles), mollifier_(mollifier), settings_(settings) {
  if (settings_.substeps < 1) throw std::invalid_argument("substeps must be at least 1");
  if (!particles_.particles().has_fluid()) particles_.particles().enable_fluid();
}

void CoupledStep::step() {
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
  lap(0);
  std::fill(p.fluid.exchange_force.begin(), p.fluid.exchange_force.end(), 0.0);
  std::fill(p.fluid.drag_coefficient.begin(), p.fluid.drag_coefficient.end(), 0.0);
  const FluidForce force = FluidForce::of(p, settings_.drag, settings_.frozen_drag);
  if (settings_.frozen_drag) force.freeze(p.velocity.data());
  particles_.advance_with(settings_.substeps, force);
  lap(1);
  if (!particles_.health().ok()) return;
  exchange_to_gas();
  lap(2);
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
  quantity_.resize(static_cast<std::size_t>(5 * n));
  double* q = quantity_.data();
  const double* exchange = p.fluid.exchange_force.data();
  const double* beta_sum = p.fluid.drag_coefficient.data();
  const double* u_f = p.fluid.velocity.data();
  const double* radius = p.radius.data();
  const CoupledSettings settings = settings_;
  const auto sums = for_each_reduce<ExchangeSums>(n, [=](index_t i, ExchangeSums& acc) {
    const double beta = beta_sum[i] / settings.substeps;
    q[i] = 4.0 / 3.0 * M_PI * radius[i] * radius[i] * radius[i];  // solid volume
    q[n + i] = beta;
    acc.coefficient += beta;
    for (int d = 0; d < 3; ++d) {
      const double f = exchange[d * n + i] / settings.substeps;
      const double s = f - beta * u_f[d * n + i];
      q[(2 + d) * n + i] = s;
      acc.exchange[d] += f;
      acc.explicit_part[d] += s;
    }
  });
  for (int d = 0; d < 3; ++d) {
    exchange_total[static_cast<std::size_t>(d)] = sums.exchange[d];
    explicit_total[static_cast<std::size_t>(d)] = sums.explicit_part[d];
  }
  coefficient_total = sums.coefficient;
  if (!settings_.two_way) return;

  const Grid& grid = mollifier_.grid();
  const index_t cells = grid.cell_count();
  fields_.resize(static_cast<std::size_t>(5 * cells));
  mollifier_.scatter5(n, p.position.data(), n, q, fields_.data());
  eps_.resize(static_cast<std::size_t>(cells));
  for (index_t c = 0; c < cells; ++c) eps_[static_cast<std::size_t>(c)] = 1.0 - fields_[static_cast<std::size_t>(c)];
  bound_volume_fraction(eps_);
  const Layout& L = gas_.volume_fraction_next.layout;
  double* eps_next = gas_.volume_fraction_next.data();
  const double* eps = eps_.data();
  for_each_cell(grid.cells[0], grid.cells[1], grid.cells[2], [=](index_t i, index_t j, index_t k) {
    eps_next[L.at(i, j, k)] = eps[grid.linear(i, j, k)];
  });
  for (int c = 0; c < 3; ++c) {
    cells_to_faces(fields_.data() + (2 + c) * cells, gas_.interphase_force[static_cast<std::size_t>(c)], c);
    cells_to_faces(fields_.data() + cells, gas_.interphase_coefficient[static_cast<std::size_t>(c)], c);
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

// Face values of a cell-centred force density along `component`, conserving the total.
// Periodic: face i (low side of cell i) gets the mean of cells i-1 and i. Bounded: the boundary
// faces carry nothing (their velocity is set by the boundary condition) and the outer halves of
// the first and last cells go to the nearest interior face.
void CoupledStep::cells_to_faces(const double* cells, Field& faces, int component) const {
  const Grid& grid = mollifier_.grid();
  const bool periodic = grid.box.periodic[static_cast<std::size_t>(component)];
  const auto shape = gas_.face_shape(component);
  const index_t n = grid.cells[static_cast<std::size_t>(component)];
  const Layout L = faces.layout;
  double* out = faces.data();
  const Grid g = grid;
  const int c = component;
  for_each_cell(shape[0], shape[1], shape[2], [=](index_t i, index_t j, index_t k) {
    const index_t face = c == 0 ? i : (c == 1 ? j : k);
    auto cell = [&](index_t m) {
      index_t at[3] = {i, j, k};
      at[c] = m;
      return cells[g.linear(at[0], at[1], at[2])];
    };
    double value = 0.0;
    if (periodic) {
      value = 0.5 * (cell(face) + cell((face + n - 1) % n));
    } else if (face > 0 && face < n) {
      value = 0.5 * (cell(face - 1) + cell(face));
      if (face == 1) value += 0.5 * cell(0);
      if (face == n - 1) value += 0.5 * cell(n - 1);
    }
    out[L.at(i, j, k)] = value;
  });
}

}  // namespace fluidbed
