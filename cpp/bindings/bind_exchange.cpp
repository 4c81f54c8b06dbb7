// Python access to the gas-particle exchange: drag laws, gas sampling at the particles and the
// coupled particle steps.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>

#include <stdexcept>
#include <string>

#include "bindings/register.hpp"
#include "coupling/drag.hpp"
#include "coupling/fluid_force.hpp"
#include "coupling/gas_sampling.hpp"
#include "particles/dem_solver.hpp"

namespace nb = nanobind;

namespace fluidbed::bindings {

DragModel drag_model(const std::string& law, const std::string& reynolds, double density, double viscosity) {
  DragModel m;
  if (law == "beetstra") m.law = DragLaw::beetstra;
  else if (law == "wen_yu") m.law = DragLaw::wen_yu;
  else if (law == "gidaspow") m.law = DragLaw::gidaspow;
  else throw std::invalid_argument("drag law must be 'beetstra', 'wen_yu' or 'gidaspow', got '" + law + "'");
  if (reynolds == "interstitial") m.reynolds = SlipReynolds::interstitial;
  else if (reynolds == "superficial") m.reynolds = SlipReynolds::superficial;
  else throw std::invalid_argument("reynolds must be 'interstitial' or 'superficial', got '" + reynolds + "'");
  m.gas_density = density;
  m.gas_viscosity = viscosity;
  return m;
}

namespace {

nb::ndarray<nb::numpy, double> vector_view(DemSolver& self, std::vector<double>& data) {
  const auto n = static_cast<std::size_t>(self.particles().count);
  return nb::ndarray<nb::numpy, double>(data.data(), {n, 3}, nb::find(&self), {1, static_cast<std::int64_t>(n)});
}

void require_fluid(DemSolver& s) {
  if (!s.particles().has_fluid()) s.particles().enable_fluid();
}

}  // namespace

void bind_exchange(nb::module_& m) {
  m.def("drag_coefficient",
        [](const std::string& law, double eps, double re) { return drag_model(law, "interstitial", 1, 1).coefficient(eps, re); },
        nb::arg("law"), nb::arg("volume_fraction"), nb::arg("reynolds"),
        "Dimensionless drag F(eps_f, Re_p) of Eq. 11 (1 for Stokes drag on an isolated sphere).");
  m.def("drag_beta",
        [](const std::string& law, const std::string& reynolds, double density, double viscosity, double diameter,
           double eps, double slip) { return drag_model(law, reynolds, density, viscosity).beta(diameter, eps, slip); },
        nb::arg("law"), nb::arg("reynolds"), nb::arg("gas_density"), nb::arg("gas_viscosity"), nb::arg("diameter"),
        nb::arg("volume_fraction"), nb::arg("slip_speed"), "beta [kg/s] of f_drag = beta (u_f - u_p).");
  m.def("sample_gas", [](const GasSolver& gas, DemSolver& dem) { sample_gas(gas, dem.particles()); },
        nb::arg("gas"), nb::arg("particles"),
        "Interpolate gas velocity, eps_f and V_p div(tau) to the particles (call compute_stress_divergence first).");

  nb::class_<DemSolver> cls = nb::borrow<nb::class_<DemSolver>>(m.attr("DemSolver"));
  cls.def("advance_coupled",
          [](DemSolver& s, std::int64_t steps, const std::string& law, const std::string& reynolds, double density,
             double viscosity, bool frozen) {
            require_fluid(s);
            const DragModel drag = drag_model(law, reynolds, density, viscosity);
            nb::gil_scoped_release release;
            const FluidForce force = FluidForce::of(s.particles(), drag, frozen);
            if (frozen) force.freeze(s.particles().velocity.data());
            s.advance_with(steps, force);
          },
          nb::arg("steps"), nb::arg("drag_law"), nb::arg("reynolds"), nb::arg("gas_density"), nb::arg("gas_viscosity"),
          nb::arg("frozen_coefficient") = false,
          "Advance with the gas force of the sampled fluid quantities; exchange_force accumulates f_inter per step.")
      .def("enable_fluid", [](DemSolver& s) { require_fluid(s); })
      .def_prop_ro("fluid_velocity", [](DemSolver& s) { require_fluid(s); return vector_view(s, s.particles().fluid.velocity); })
      .def_prop_ro("stress_force", [](DemSolver& s) { require_fluid(s); return vector_view(s, s.particles().fluid.stress_force); })
      .def_prop_ro("exchange_force", [](DemSolver& s) { require_fluid(s); return vector_view(s, s.particles().fluid.exchange_force); })
      .def_prop_ro("fluid_volume_fraction", [](DemSolver& s) {
        require_fluid(s);
        auto& v = s.particles().fluid.volume_fraction;
        return nb::ndarray<nb::numpy, double>(v.data(), {v.size()}, nb::find(&s));
      })
      .def_prop_ro("drag_coefficient", [](DemSolver& s) {
        require_fluid(s);
        auto& v = s.particles().fluid.drag_coefficient;
        return nb::ndarray<nb::numpy, double>(v.data(), {v.size()}, nb::find(&s));
      }, "Sum over the steps since the last reset of beta [kg/s] (f_drag = beta (u_f - u_p)).");
}

}  // namespace fluidbed::bindings
