#pragma once
#include <nanobind/nanobind.h>

namespace fluidbed::bindings {
void bind_core(nanobind::module_& m);
void bind_particles(nanobind::module_& m);
void bind_gas(nanobind::module_& m);
void bind_coupling(nanobind::module_& m);
}  // namespace fluidbed::bindings
