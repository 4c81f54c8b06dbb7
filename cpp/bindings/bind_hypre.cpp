// The pressure solve across ranks (cpp/poisson/hypre_poisson.hpp), for tests and benchmarks:
// each rank passes its block with BlockHalo's ghosted shape.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/array.h>
#include <nanobind/stl/string.h>

#include <stdexcept>

#include "bindings/register.hpp"
#include "poisson/hypre_poisson.hpp"

namespace nb = nanobind;

namespace fluidbed::bindings {

#if defined(FLUIDBED_WITH_MPI) && defined(FLUIDBED_WITH_HYPRE)
namespace {

PoissonBC bc_from(const std::string& s) {
  if (s == "periodic") return PoissonBC::periodic;
  if (s == "neumann") return PoissonBC::neumann;
  if (s == "dirichlet") return PoissonBC::dirichlet;
  throw std::invalid_argument("Poisson boundary '" + s + "' is not one of periodic, neumann, dirichlet");
}

template <class Array>
void check_shape(const HyprePoisson& p, const Array& a, const char* what) {
  const Layout& L = p.layout();
  for (int d = 0; d < 3; ++d)
    if (a.shape(d) != static_cast<std::size_t>(L.e[d]))
      throw std::invalid_argument(std::string(what) + " must have the block's shape with its ghost layer " +
                                  "(HyprePoisson.shape)");
}

}  // namespace

void bind_hypre(nb::module_& m) {
  m.attr("with_hypre") = true;
  using Rhs = nb::ndarray<const double, nb::c_contig, nb::ndim<3>, nb::device::cpu>;
  using Block = nb::ndarray<double, nb::numpy, nb::c_contig, nb::ndim<3>>;
  nb::class_<HyprePoisson>(m, "HyprePoisson",
                           "lap(x) = rhs on one rank's block, solved across ranks by hypre "
                           "(cpp/poisson/hypre_poisson.hpp).")
      .def("__init__",
           [](HyprePoisson* self, const Decomposition& d, int rank, int fortran_comm, std::array<double, 3> length,
              std::array<std::string, 3> lo, std::array<std::string, 3> hi, const std::string& preconditioner,
              double tolerance, int max_iterations) {
             PoissonSpec spec;
             for (int k = 0; k < 3; ++k) {
               spec.cells[k] = d.cells[k];
               spec.spacing[k] = length[k] / static_cast<double>(d.cells[k]);
               spec.lo[k] = bc_from(lo[k]);
               spec.hi[k] = bc_from(hi[k]);
             }
             const HyprePreconditioner p = hypre_preconditioner_from(preconditioner);
             nb::gil_scoped_release release;  // collective: other ranks' threads must not wait on the GIL
             new (self) HyprePoisson(spec, d, rank, MPI_Comm_f2c(fortran_comm), p);
             self->tolerance = tolerance;
             self->max_iterations = max_iterations;
           },
           nb::arg("decomposition"), nb::arg("rank"), nb::arg("comm"), nb::arg("length"), nb::arg("lo"),
           nb::arg("hi"), nb::arg("preconditioner") = "pfmg", nb::arg("tolerance") = 1e-10,
           nb::arg("max_iterations") = 200,
           "comm: the communicator's Fortran handle (mpi4py: comm.py2f()); length: the whole box; "
           "lo, hi: periodic / neumann / dirichlet per direction; preconditioner: pfmg or smg.")
      .def_prop_ro("shape", [](const HyprePoisson& p) { return p.layout().e; }, "The block's cells with ghosts.")
      .def_prop_ro("name", &HyprePoisson::name)
      .def_rw("tolerance", &HyprePoisson::tolerance)
      .def_rw("absolute_tolerance", &HyprePoisson::absolute_tolerance)
      .def_rw("max_iterations", &HyprePoisson::max_iterations)
      .def("solve",
           [](HyprePoisson& p, Rhs rhs, Block x) {
             check_shape(p, rhs, "rhs");
             check_shape(p, x, "x");
             SolveReport r;
             {
               nb::gil_scoped_release release;
               r = p.solve(rhs.data(), x.data());
             }
             nb::dict d;
             d["iterations"] = r.iterations;
             d["relative_residual"] = r.relative_residual;
             d["rhs_norm"] = r.rhs_norm;
             return d;
           },
           nb::arg("rhs"), nb::arg("x"),
           "Solve on the interior cells: x is the initial guess and receives the solution (its "
           "neighbour and periodic ghosts filled). Returns iterations, relative_residual, rhs_norm.");
}
#else
void bind_hypre(nb::module_& m) { m.attr("with_hypre") = false; }
#endif

}  // namespace fluidbed::bindings
