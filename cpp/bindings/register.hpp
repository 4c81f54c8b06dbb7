#pragma once
#include <nanobind/nanobind.h>

namespace fluidbed::bindings {
void bind_core(nanobind::module_& m);
void bind_particles(nanobind::module_& m);
void bind_exchange(nanobind::module_& m);  // after particles and gas: extends DemSolver
void bind_gas(nanobind::module_& m);
void bind_coupling(nanobind::module_& m);
}  // namespace fluidbed::bindings
