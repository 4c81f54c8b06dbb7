#include <nanobind/nanobind.h>

#include "bindings/register.hpp"
#include "core/parallel.hpp"

namespace nb = nanobind;

namespace fluidbed::bindings {

void bind_core(nb::module_& m) {
  m.def("max_threads", &max_threads, "Number of OpenMP threads the core uses.");
  m.def("set_threads", &set_threads, nb::arg("n"), "Set the number of OpenMP threads.");
}

}  // namespace fluidbed::bindings
