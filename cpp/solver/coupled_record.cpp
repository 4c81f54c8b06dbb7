// CoupledStep's chunk of gas steps and the record of each (coupled_record.hpp).
#include <omp.h>

#include <cmath>
#include <limits>

#include "core/field.hpp"
#include "core/order_statistic.hpp"
#include "core/reduce.hpp"
#include "solver/coupled_step.hpp"

namespace fluidbed {

void CoupledStep::advance(std::int64_t particle_steps) {
  std::int64_t done = 0;
  while (done < particle_steps && health().ok()) {
    step(done > 0);  // the chunk's particle step records, from its first gas step on
    done += settings_.substeps;
    if (!health().ok()) break;  // the failed step keeps no record; the run stops on it
    const double start = omp_get_wtime();
    CoupledRecord record = measure();
    seconds[4] += omp_get_wtime() - start;
    record.next_substeps = control_.after_gas_step(record.gas_cfl, settings_.substeps);
    settings_.substeps = record.next_substeps;
    records_.push_back(record);
  }
}

CoupledRecord CoupledStep::measure() {
  const ParticleStore& p = particles_.particles();
  const GridBlock& block = gas_.block();
  CoupledRecord r;
  r.step = particles_.step;
  r.time = particles_.time;
  r.substeps = r.next_substeps = settings_.substeps;
  r.pressure_drop = pressure_drop();
  heights_.clear();
  double volume = 0.0;
  for (index_t i = 0; i < p.count; ++i) {
    if (!p.ghost.empty() && p.ghost[static_cast<std::size_t>(i)]) continue;
    const double radius = p.radius[static_cast<std::size_t>(i)];
    volume += 4.0 / 3.0 * M_PI * radius * radius * radius;
    heights_.push_back(p.position[static_cast<std::size_t>(i)]);
  }
  r.solid_volume = block.sum_all(volume);
  const double total = block.sum_all(static_cast<double>(heights_.size()));
  const double k = std::max(1.0, std::ceil(settings_.bed_height_fraction * total));
  r.bed_height = total > 0 ? kth_smallest(heights_, k, block) : std::numeric_limits<double>::quiet_NaN();
  r.bed_volume_fraction = mean_volume_fraction_below(r.bed_height);
  const auto [energy, cfl] = gas_energy_and_cfl();
  r.gas_kinetic_energy = energy;
  r.gas_cfl = cfl;
  r.particle_kinetic_energy = particles_.kinetic_energy();
  r.exchange = exchange_total;
  r.floor_hits = static_cast<std::int64_t>(block.sum_all(static_cast<double>(floor_hits)));
  return r;
}

double CoupledStep::pressure_drop() const {
  const GridBlock& block = gas_.block();
  const Layout& L = gas_.layout();
  const Grid& g = gas_.settings().grid;
  const double* p = gas_.pressure.data();
  auto row_sum = [&](index_t i) {
    return interior_sum(Layout::of({1, L.n[1], L.n[2]}), [&](index_t, index_t j, index_t k) { return p[L.at(i, j, k)]; });
  };
  const bool bottom = block.first_cell()[0] == 0;
  const bool top = block.first_cell()[0] + L.n[0] == g.cells[0];
  const double row = static_cast<double>(g.cells[1] * g.cells[2]);
  const double bottom_sum = block.sum_all(bottom ? row_sum(0) : 0.0);
  const double top_sum = block.sum_all(top ? row_sum(L.n[0] - 1) : 0.0);
  const double head = gas_.settings().density * -gas_.settings().gravity[0] * (g.box.length[0] - g.spacing(0));
  return bottom_sum / row - top_sum / row - head;
}

double CoupledStep::mean_volume_fraction_below(double height) const {
  const GridBlock& block = gas_.block();
  const Layout& L = gas_.layout();
  const Grid& g = gas_.settings().grid;
  const double* eps = gas_.volume_fraction.data();
  auto below = [&](index_t i) {
    return (static_cast<double>(block.first_cell()[0] + i) + 0.5) * g.box.length[0] / static_cast<double>(g.cells[0]) <
           height;
  };
  index_t rows = 0;
  for (index_t i = 0; i < L.n[0]; ++i) rows += below(i) ? 1 : 0;
  const double sum = block.sum_all(interior_sum(L, [&](index_t i, index_t j, index_t k) {
    return below(i) ? eps[L.at(i, j, k)] : 0.0;
  }));
  const double count = block.sum_all(static_cast<double>(rows * L.n[1] * L.n[2]));
  return count > 0 ? sum / count : std::numeric_limits<double>::quiet_NaN();
}

namespace {
struct GasSums {
  double energy = 0.0;
  double fastest[3] = {0.0, 0.0, 0.0};
  void merge(const GasSums& o) {
    energy += o.energy;
    for (int d = 0; d < 3; ++d) fastest[d] = max_of(fastest[d], o.fastest[d]);
  }
};
}  // namespace

std::array<double, 2> CoupledStep::gas_energy_and_cfl() {
  const Layout& L = gas_.layout();
  const Grid& g = gas_.settings().grid;
  const index_t cells = L.interior_count();
  cell_velocity_.resize(static_cast<std::size_t>(3 * cells));
  gas_.cell_velocity(cell_velocity_.data());
  const double* u = cell_velocity_.data();
  const double* eps = gas_.volume_fraction.data();
  const index_t n1 = L.n[1], n2 = L.n[2];
  const Layout layout = L;
  const index_t plane = n1 * n2;
  const auto sums = for_each_reduce<GasSums>(cells, [=](index_t c, GasSums& acc) {
    // (i, j, k) of cell c with one division in 2-D and two in 3-D (they dominated this pass)
    const index_t i = c / plane, in_plane = c - i * plane;
    const index_t j = n2 == 1 ? in_plane : in_plane / n2, k = in_plane - j * n2;
    double u2 = 0.0;
    for (int d = 0; d < 3; ++d) {
      const double v = u[3 * c + d];
      u2 += v * v;
      acc.fastest[d] = max_of(acc.fastest[d], std::abs(v));
    }
    acc.energy += eps[layout.at(i, j, k)] * u2;
  });
  const GridBlock& block = gas_.block();
  const double gas_step = particles_.settings().time_step * settings_.substeps;
  double cfl = 0.0;
  for (int d = 0; d < 3; ++d) cfl = max_of(cfl, block.max_all(sums.fastest[d]) * gas_step / g.spacing(d));
  const double energy = 0.5 * gas_.settings().density * block.sum_all(sums.energy) * g.spacing(0) * g.spacing(1) * g.spacing(2);
  return {energy, cfl};
}

}  // namespace fluidbed
