// Python access to the coupled time step (cpp/solver): one call per gas step.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/array.h>
#include <nanobind/stl/string.h>

#include <string>

#include "bindings/register.hpp"
#include "solver/coupled_step.hpp"

namespace nb = nanobind;

namespace fluidbed::bindings {

void bind_solver(nb::module_& m) {
  nb::class_<CoupledStep>(m, "CoupledStep",
                          "The coupled step of §3.3 over a gas solver, a particle solver and a mollifier "
                          "(kept alive by it): sample, particle substeps, mollify, gas step.")
      .def(
          "__init__",
          [](CoupledStep* self, GasSolver& gas, DemSolver& particles, const Mollifier& mollifier, int substeps,
             const std::string& drag_law, const std::string& reynolds, double gas_density, double gas_viscosity,
             bool frozen_drag, bool two_way, double volume_fraction_floor, bool polydisperse) {
            CoupledSettings s;
            s.substeps = substeps;
            s.drag = drag_model(drag_law, reynolds, gas_density, gas_viscosity);
            s.frozen_drag = frozen_drag;
            s.two_way = two_way;
            s.volume_fraction_floor = volume_fraction_floor;
            s.polydisperse = polydisperse;
            nb::gil_scoped_release release;  // collective on several ranks
            new (self) CoupledStep(gas, particles, mollifier, s);
          },
          nb::arg("gas"), nb::arg("particles"), nb::arg("mollifier"), nb::arg("substeps"), nb::arg("drag_law"),
          nb::arg("reynolds"), nb::arg("gas_density"), nb::arg("gas_viscosity"), nb::arg("frozen_drag"),
          nb::arg("two_way"), nb::arg("volume_fraction_floor"), nb::arg("polydisperse") = false, nb::keep_alive<1, 2>(), nb::keep_alive<1, 3>(),
          nb::keep_alive<1, 4>())
      .def("step", &CoupledStep::step, nb::call_guard<nb::gil_scoped_release>(), "One gas step.")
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
        const char* parts[4] = {"interpolation", "particles (collisions, drag, integration)", "mollification", "gas solver"};
        for (int k = 0; k < 4; ++k) out[parts[k]] = s.seconds[static_cast<std::size_t>(k)];
        return out;
      }, "Wall time per part of the step, summed over the steps.")
      .def_prop_ro("health", [](const CoupledStep& s) { return health_tuple(s.health()); },
                   "(issue, step, value) of the first failed step, particles' or gas's; 'none' while all is well.")
      .def("reset_seconds", [](CoupledStep& s) { s.seconds = {}; });
}

}  // namespace fluidbed::bindings
