// The one Python module over the C++ core. Each subsystem registers its own classes in a file
// of its own (bind_<subsystem>.cpp) so that the module stays a list.
#include <nanobind/nanobind.h>

#include "bindings/register.hpp"

NB_MODULE(_core, m) {
  m.doc() = "fluidbed compute core (C++20, OpenMP)";
  fluidbed::bindings::bind_core(m);
  fluidbed::bindings::bind_hypre(m);
  fluidbed::bindings::bind_particles(m);
  fluidbed::bindings::bind_gas(m);
  fluidbed::bindings::bind_coupling(m);
  fluidbed::bindings::bind_exchange(m);
  fluidbed::bindings::bind_solver(m);
}
