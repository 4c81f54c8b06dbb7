#pragma once
#include <nanobind/nanobind.h>

#include <string>

#include "core/health.hpp"
#include "coupling/drag.hpp"

namespace fluidbed::bindings {
void bind_core(nanobind::module_& m);
void bind_hypre(nanobind::module_& m);  // after core: takes its Decomposition
void bind_particles(nanobind::module_& m);
void bind_exchange(nanobind::module_& m);  // after particles and gas: extends DemSolver
void bind_gas(nanobind::module_& m);
void bind_coupling(nanobind::module_& m);
void bind_solver(nanobind::module_& m);  // after all the others: composes their classes
// The drag model named in a case ("beetstra", "wen_yu", "gidaspow"; "interstitial"/"superficial").
DragModel drag_model(const std::string& law, const std::string& reynolds, double density, double viscosity);
// A Health as Python sees it: (issue name, step, value).
inline nanobind::tuple health_tuple(const Health& h) {
  return nanobind::make_tuple(std::string(health_issue_name(h.issue)), h.step, h.value);
}
}  // namespace fluidbed::bindings
