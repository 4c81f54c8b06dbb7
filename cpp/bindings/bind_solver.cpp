// Python access to the coupled time step (cpp/solver): one call per chunk of gas steps.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/array.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <string>

#include "bindings/register.hpp"
#include "solver/coupled_step.hpp"

namespace nb = nanobind;

namespace fluidbed::bindings {

namespace {

// The records as columns (the names of coupling.csv; bed_weight is the caller's, from the
// solid volume).
nb::dict record_columns(const std::vector<CoupledRecord>& records) {
  nb::dict out;
  auto column = [&](const char* name, auto value) {
    nb::list values;
    for (const CoupledRecord& r : records) values.append(value(r));
    out[name] = values;
  };
  column("step", [](const CoupledRecord& r) { return r.step; });
  column("time", [](const CoupledRecord& r) { return r.time; });
  column("pressure_drop", [](const CoupledRecord& r) { return r.pressure_drop; });
  column("solid_volume", [](const CoupledRecord& r) { return r.solid_volume; });
  column("bed_height", [](const CoupledRecord& r) { return r.bed_height; });
  column("bed_volume_fraction", [](const CoupledRecord& r) { return r.bed_volume_fraction; });
  column("gas_kinetic_energy", [](const CoupledRecord& r) { return r.gas_kinetic_energy; });
  column("particle_kinetic_energy", [](const CoupledRecord& r) { return r.particle_kinetic_energy; });
  column("exchange_x", [](const CoupledRecord& r) { return r.exchange[0]; });
  column("exchange_y", [](const CoupledRecord& r) { return r.exchange[1]; });
  column("exchange_z", [](const CoupledRecord& r) { return r.exchange[2]; });
  column("floor_hits", [](const CoupledRecord& r) { return r.floor_hits; });
  column("gas_cfl", [](const CoupledRecord& r) { return r.gas_cfl; });
  column("substeps", [](const CoupledRecord& r) { return r.substeps; });
  column("next_substeps", [](const CoupledRecord& r) { return r.next_substeps; });
  return out;
}

}  // namespace

void bind_solver(nb::module_& m) {
  nb::class_<CoupledStep>(m, "CoupledStep",
                          "The coupled step of §3.3 over a gas solver, a particle solver and a mollifier "
                          "(kept alive by it): sample, particle substeps, mollify, gas step.")
      .def(
          "__init__",
          [](CoupledStep* self, GasSolver& gas, DemSolver& particles, const Mollifier& mollifier, int substeps,
             const std::string& drag_law, const std::string& reynolds, double gas_density, double gas_viscosity,
             bool frozen_drag, bool two_way, double volume_fraction_floor, bool polydisperse,
             double bed_height_fraction, double gas_cfl_limit, double inlet_ramp_time) {
            CoupledSettings s;
            s.substeps = substeps;
            s.drag = drag_model(drag_law, reynolds, gas_density, gas_viscosity);
            s.frozen_drag = frozen_drag;
            s.two_way = two_way;
            s.volume_fraction_floor = volume_fraction_floor;
            s.polydisperse = polydisperse;
            s.bed_height_fraction = bed_height_fraction;
            s.gas_cfl_limit = gas_cfl_limit;
            s.inlet_ramp_time = inlet_ramp_time;
            nb::gil_scoped_release release;  // collective on several ranks
            new (self) CoupledStep(gas, particles, mollifier, s);
          },
          nb::arg("gas"), nb::arg("particles"), nb::arg("mollifier"), nb::arg("substeps"), nb::arg("drag_law"),
          nb::arg("reynolds"), nb::arg("gas_density"), nb::arg("gas_viscosity"), nb::arg("frozen_drag"),
          nb::arg("two_way"), nb::arg("volume_fraction_floor"), nb::arg("polydisperse") = false,
          nb::arg("bed_height_fraction") = 0.99, nb::arg("gas_cfl_limit") = 0.0,
          nb::arg("inlet_ramp_time") = 0.0, nb::keep_alive<1, 2>(), nb::keep_alive<1, 3>(),
          nb::keep_alive<1, 4>())
      .def("step", [](CoupledStep& s) { s.step(); }, nb::call_guard<nb::gil_scoped_release>(),
           "One gas step, without a record or the gas-step control (see advance).")
      .def("advance", &CoupledStep::advance, nb::arg("particle_steps"), nb::call_guard<nb::gil_scoped_release>(),
           "Whole gas steps until at least particle_steps particle steps are done or a step fails, "
           "each recorded (take_records) and followed by the gas-step control. Collective.")
      .def("take_records", [](CoupledStep& s) { return record_columns(s.take_records()); },
           "The records of the gas steps advanced since the last call, as columns; cleared.")
      .def("measure", [](CoupledStep& s) {
             std::vector<CoupledRecord> one;
             {
               nb::gil_scoped_release release;
               one.push_back(s.measure());
             }
             return record_columns(one);
           },
           "The record of the current state, as columns of one row. Collective.")
      .def_prop_rw("calm_steps", [](CoupledStep& s) { return s.gas_step_control().calm; },
                   [](CoupledStep& s, int calm) { s.gas_step_control().calm = calm; },
                   "Gas steps in a row calm enough to give a substep back (checkpointed).")
      .def_prop_rw("substeps", &CoupledStep::substeps, &CoupledStep::set_substeps,
                   "Particle steps per gas step (at least 1); may change between gas steps.")
      .def(
          "gas_fraction",
          [](CoupledStep& s, nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu> volume,
             std::array<index_t, 3> cells) {
            if (static_cast<index_t>(volume.shape(0)) != s.particle_rows())
              throw std::invalid_argument("volume has " + std::to_string(volume.shape(0)) + " entries, the store " +
                                          std::to_string(s.particle_rows()) + " rows");
            if (cells[0] * cells[1] * cells[2] != s.block_cells())
              throw std::invalid_argument("cells do not match the gas block's");
            std::vector<double> eps;
            {
              nb::gil_scoped_release release;
              eps = s.gas_fraction(volume.data());
            }
            auto* data = new std::vector<double>(std::move(eps));
            nb::capsule owner(data, [](void* p) noexcept { delete static_cast<std::vector<double>*>(p); });
            return nb::ndarray<nb::numpy, double>(
                data->data(), {std::size_t(cells[0]), std::size_t(cells[1]), std::size_t(cells[2])}, owner);
          },
          nb::arg("volume"), nb::arg("cells"),
          "eps_f = 1 - the mollified solid volume (volume per storage row) on this block's cells, "
          "bounded by the floor (counted in floor_hits). Collective on several ranks.")
      .def_ro("exchange_total", &CoupledStep::exchange_total,
              "Sum over particles of the substep-averaged f_inter of the last step [N].")
      .def_ro("explicit_total", &CoupledStep::explicit_total, "Its explicit part S_p, summed [N].")
      .def_ro("coefficient_total", &CoupledStep::coefficient_total, "Sum of the drag coefficients beta [kg/s].")
      .def_rw("floor_hits", &CoupledStep::floor_hits, "Cells raised to the volume-fraction floor so far.")
      .def_prop_ro("seconds", [](const CoupledStep& s) {
        nb::dict out;
        const char* parts[5] = {"interpolation", "particles (collisions, drag, integration)", "mollification",
                                "gas solver", "records (diagnostics)"};
        for (int k = 0; k < 5; ++k) out[parts[k]] = s.seconds[static_cast<std::size_t>(k)];
        return out;
      }, "Wall time per part of the step, summed over the steps.")
      .def_prop_ro("health", [](const CoupledStep& s) { return health_tuple(s.health()); },
                   "(issue, step, value) of the first failed step, particles' or gas's; 'none' while all is well.")
      .def("reset_seconds", [](CoupledStep& s) { s.seconds = {}; });
}

}  // namespace fluidbed::bindings
