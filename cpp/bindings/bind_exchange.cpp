// Python access to the gas-particle exchange: the drag laws, and the per-particle gas samples
// that the coupled step (bind_solver.cpp) needs.
#include <nanobind/nanobind.h>
#include <nanobind/stl/string.h>

#include <stdexcept>
#include <string>

#include "bindings/register.hpp"
#include "coupling/drag.hpp"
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

void bind_exchange(nb::module_& m) {
  m.def("drag_coefficient",
        [](const std::string& law, double eps, double re) { return drag_model(law, "interstitial", 1, 1).coefficient(eps, re); },
        nb::arg("law"), nb::arg("volume_fraction"), nb::arg("reynolds"),
        "Dimensionless drag F(eps_f, Re_p) of Eq. 11 (1 for Stokes drag on an isolated sphere).");
  m.def("drag_beta",
        [](const std::string& law, const std::string& reynolds, double density, double viscosity, double diameter,
           double eps, double slip, double mean_diameter) {
          const DragModel model = drag_model(law, reynolds, density, viscosity);
          return mean_diameter > 0.0 ? model.beta(diameter, eps, slip, mean_diameter) : model.beta(diameter, eps, slip);
        },
        nb::arg("law"), nb::arg("reynolds"), nb::arg("gas_density"), nb::arg("gas_viscosity"), nb::arg("diameter"),
        nb::arg("volume_fraction"), nb::arg("slip_speed"), nb::arg("mean_diameter") = 0.0,
        "beta [kg/s] of f_drag = beta (u_f - u_p); with mean_diameter > 0, in a mixture of that local "
        "Sauter mean diameter (polydisperse drag).");
  nb::class_<DemSolver> cls = nb::borrow<nb::class_<DemSolver>>(m.attr("DemSolver"));
  cls.def("enable_fluid", [](DemSolver& s) {
    if (!s.particles().has_fluid()) s.particles().enable_fluid();
  }, "Allocate the per-particle gas samples that the coupled step needs.");
}

}  // namespace fluidbed::bindings
