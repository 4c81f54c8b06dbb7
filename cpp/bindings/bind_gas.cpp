// Python view of the gas solver and of the pressure solvers. Fields are numpy arrays that alias
// the core's storage (no copy) through strides over the ghosted layout: cell fields are
// (n0, n1, n2); the faces of component c are (n0, n1, n2) with n_c + 1 along c when c is bounded
// (index i along c is the face at x_c = lo + i h_c).
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/array.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <memory>
#include <stdexcept>
#include <string>

#include "bindings/register.hpp"
#include "core/rank_block.hpp"
#include "gas/gas_solver.hpp"
#include "poisson/fft_poisson.hpp"
#include "poisson/multigrid.hpp"

namespace nb = nanobind;

namespace fluidbed::bindings {

namespace {

using Array3 = nb::ndarray<nb::numpy, double, nb::ndim<3>>;
using Input3 = nb::ndarray<const double, nb::ndim<3>, nb::device::cpu>;

GasBoundary boundary_from(const std::string& s, const char* key) {
  if (s == "periodic") return GasBoundary::periodic;
  if (s == "inflow") return GasBoundary::inflow;
  if (s == "outflow") return GasBoundary::outflow;
  if (s == "slip_wall") return GasBoundary::slip_wall;
  if (s == "noslip_wall") return GasBoundary::noslip_wall;
  throw std::invalid_argument(std::string(key) + ": '" + s +
                              "' is not one of periodic, inflow, outflow, slip_wall, noslip_wall");
}

PoissonBC poisson_bc_from(const std::string& s) {
  if (s == "periodic") return PoissonBC::periodic;
  if (s == "neumann") return PoissonBC::neumann;
  if (s == "dirichlet") return PoissonBC::dirichlet;
  throw std::invalid_argument("Poisson boundary '" + s +
                              "' is not one of periodic, neumann, dirichlet");
}

PressureMethod method_from(const std::string& s) {
  if (s == "auto") return PressureMethod::automatic;
  if (s == "multigrid") return PressureMethod::multigrid;
  if (s == "fft") return PressureMethod::fft;
  if (s == "hypre") return PressureMethod::hypre;
  throw std::invalid_argument("pressure_solver '" + s + "' is not one of auto, multigrid, fft, hypre");
}

Array3 field_view(nb::handle owner, Field& f, const std::array<index_t, 3>& shape) {
  const Layout& L = f.layout;
  return Array3(f.data() + L.offset,
                {static_cast<size_t>(shape[0]), static_cast<size_t>(shape[1]),
                 static_cast<size_t>(shape[2])},
                owner, {L.s[0], L.s[1], L.s[2]});
}

nb::dict report_dict(const SolveReport& r) {
  nb::dict d;
  d["iterations"] = r.iterations;
  d["relative_residual"] = r.relative_residual;
  d["rhs_norm"] = r.rhs_norm;
  return d;
}

// Stand-alone pressure solver, for tests and benchmarks.
struct PoissonHandle {
  PoissonSpec spec;
  std::unique_ptr<PoissonSolver> solver;
  Field rhs, x;
  SolveReport last;
};

void copy_in(const Input3& a, Field& f) {
  const Layout& L = f.layout;
  if (a.shape(0) != static_cast<size_t>(L.n[0]) || a.shape(1) != static_cast<size_t>(L.n[1]) ||
      a.shape(2) != static_cast<size_t>(L.n[2]))
    throw std::invalid_argument("array shape does not match the grid cells");
  auto v = a.view();
  for (index_t i = 0; i < L.n[0]; ++i)
    for (index_t j = 0; j < L.n[1]; ++j)
      for (index_t k = 0; k < L.n[2]; ++k) f.values[L.at(i, j, k)] = v(i, j, k);
}

nb::ndarray<nb::numpy, double> copy_out(const Field& f) {
  const Layout& L = f.layout;
  auto* data = new double[static_cast<size_t>(L.interior_count())];
  for (index_t i = 0; i < L.n[0]; ++i)
    for (index_t j = 0; j < L.n[1]; ++j)
      for (index_t k = 0; k < L.n[2]; ++k)
        data[(i * L.n[1] + j) * L.n[2] + k] = f.values[L.at(i, j, k)];
  nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<double*>(p); });
  return nb::ndarray<nb::numpy, double>(
      data, {static_cast<size_t>(L.n[0]), static_cast<size_t>(L.n[1]), static_cast<size_t>(L.n[2])},
      owner);
}

// The block of the grid this process holds: the whole grid without a decomposition.
std::unique_ptr<GridBlock> grid_block_for(const Decomposition* decomposition, int fortran_comm) {
  if (decomposition == nullptr) return nullptr;
#ifdef FLUIDBED_WITH_MPI
  MPI_Comm comm = MPI_Comm_f2c(fortran_comm);
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  return std::make_unique<RankBlock>(*decomposition, rank, comm);
#else
  (void)fortran_comm;
  throw std::invalid_argument("this build has no MPI: a decomposition cannot be run");
#endif
}

}  // namespace

void bind_gas(nb::module_& m) {
  nb::class_<PoissonHandle>(m, "PoissonSolver",
                            "Pressure-equation solver lap(x) = rhs on a cell-centred grid")
      .def(
          "__init__",
          [](PoissonHandle* self, std::array<index_t, 3> cells, std::array<double, 3> length,
             std::array<std::string, 3> lo, std::array<std::string, 3> hi,
             const std::string& method, double tolerance, int max_iterations) {
            new (self) PoissonHandle();
            for (int d = 0; d < 3; ++d) {
              self->spec.cells[d] = cells[d];
              self->spec.spacing[d] = length[d] / static_cast<double>(cells[d]);
              self->spec.lo[d] = poisson_bc_from(lo[d]);
              self->spec.hi[d] = poisson_bc_from(hi[d]);
            }
            self->spec.validate();
            if (method == "fft")
              self->solver = std::make_unique<FftPoisson>(self->spec);
            else if (method == "multigrid")
              self->solver = std::make_unique<MultigridCG>(self->spec);
            else
              throw std::invalid_argument("method '" + method + "' is not one of multigrid, fft");
            self->solver->tolerance = tolerance;
            self->solver->max_iterations = max_iterations;
            self->rhs = Field(self->spec.layout());
            self->x = Field(self->spec.layout());
          },
          nb::arg("cells"), nb::arg("length"), nb::arg("lo"), nb::arg("hi"),
          nb::arg("method") = "multigrid", nb::arg("tolerance") = 1e-10,
          nb::arg("max_iterations") = 200)
      .def(
          "solve",
          [](PoissonHandle& s, const Input3& rhs) {
            copy_in(rhs, s.rhs);
            s.x.fill(0.0);
            {
              nb::gil_scoped_release release;
              s.last = s.solver->solve(s.rhs.data(), s.x.data());
            }
            return copy_out(s.x);
          },
          nb::arg("rhs"), "Solve lap(x) = rhs from x = 0; returns x (zero mean if singular).")
      .def(
          "apply",
          [](PoissonHandle& s, const Input3& x) {
            copy_in(x, s.x);
            Field y(s.spec.layout());
            apply_laplacian(s.spec, s.x.data(), y.data());
            return copy_out(y);
          },
          nb::arg("x"), "The discrete Laplacian of x.")
      .def_prop_ro("report", [](PoissonHandle& s) { return report_dict(s.last); })
      .def_prop_ro("name", [](PoissonHandle& s) { return s.solver->name(); })
      .def_prop_ro("levels", [](PoissonHandle& s) {
        auto* mg = dynamic_cast<MultigridCG*>(s.solver.get());
        return mg ? mg->level_count() : 0;
      });

  nb::class_<GasSolver>(m, "GasSolver", "Volume-filtered low-Mach gas solver (paper Eqs. 1-4)")
      .def(
          "__init__",
          [](GasSolver* self, std::array<index_t, 3> cells, std::array<double, 3> lo,
             std::array<double, 3> length, std::array<std::string, 3> boundary_lo,
             std::array<std::string, 3> boundary_hi, double density, double viscosity,
             std::array<double, 3> gravity, double inflow_velocity, int sub_iterations,
             const std::string& pressure_solver, double pressure_tolerance,
             int pressure_max_iterations, bool implicit_viscous, const Decomposition* decomposition,
             int fortran_comm) {
            GasSettings s;
            s.grid.cells = cells;
            s.grid.box.lo = lo;
            s.grid.box.length = length;
            for (int d = 0; d < 3; ++d) {
              s.lo[d] = boundary_from(boundary_lo[d], "boundary_lo");
              s.hi[d] = boundary_from(boundary_hi[d], "boundary_hi");
              s.grid.box.periodic[d] = s.lo[d] == GasBoundary::periodic;
            }
            s.density = density;
            s.viscosity = viscosity;
            s.gravity = gravity;
            s.inflow_velocity = inflow_velocity;
            s.sub_iterations = sub_iterations;
            s.pressure_method = method_from(pressure_solver);
            s.pressure_tolerance = pressure_tolerance;
            s.pressure_max_iterations = pressure_max_iterations;
            s.implicit_viscous = implicit_viscous;
            std::unique_ptr<GridBlock> block = grid_block_for(decomposition, fortran_comm);
            nb::gil_scoped_release release;  // collective: other ranks' threads must not wait on the GIL
            new (self) GasSolver(s, std::move(block));
          },
          nb::arg("cells"), nb::arg("lo"), nb::arg("length"), nb::arg("boundary_lo"),
          nb::arg("boundary_hi"), nb::arg("density"), nb::arg("viscosity"), nb::arg("gravity"),
          nb::arg("inflow_velocity"), nb::arg("sub_iterations"), nb::arg("pressure_solver"),
          nb::arg("pressure_tolerance"), nb::arg("pressure_max_iterations"),
          nb::arg("implicit_viscous") = true, nb::arg("decomposition") = nb::none(), nb::arg("comm") = 0,
          "With a decomposition (and comm, an mpi4py communicator's py2f()), this rank's block of "
          "the grid: fields have the block's shape (cells, block_first_cell).")
      .def("step", &GasSolver::step, nb::arg("dt"), nb::call_guard<nb::gil_scoped_release>(),
           "Advance one step of size dt from volume_fraction to volume_fraction_next.")
      .def(
          "advance",
          [](GasSolver& s, double dt, std::int64_t steps) {
            for (std::int64_t n = 0; n < steps; ++n) s.step(dt);
          },
          nb::arg("dt"), nb::arg("steps"), nb::call_guard<nb::gil_scoped_release>(),
          "Advance a number of steps with a fixed volume_fraction_next.")
      .def("refresh", &GasSolver::refresh,
           "Recompute interstitial velocities and ghosts after editing the state in place.")
      .def(
          "cell_velocity",
          [](GasSolver& s) {
            const Layout& L = s.layout();
            const size_t n = static_cast<size_t>(L.interior_count());
            auto* data = new double[n * 3];
            s.cell_velocity(data);
            nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<double*>(p); });
            return nb::ndarray<nb::numpy, double>(
                data,
                {static_cast<size_t>(L.n[0]), static_cast<size_t>(L.n[1]),
                 static_cast<size_t>(L.n[2]), 3},
                owner);
          },
          "Interstitial gas velocity at cell centres, (n0, n1, n2, 3) (a copy).")
      .def_rw("time", &GasSolver::time)
      .def_rw("step_count", &GasSolver::step_count)
      .def_prop_ro("cells", [](GasSolver& s) { return s.layout().n; }, "This block's cells (the grid's on one rank).")
      .def_prop_ro("block_first_cell", [](GasSolver& s) { return s.block().first_cell(); },
                   "Global index of the block's first cell.")
      .def_prop_ro("global_cells", [](GasSolver& s) { return s.block().global_cells(); })
      .def_prop_ro("pressure_solver", [](GasSolver& s) { return s.pressure_solver().name(); })
      .def_prop_ro("inflow_rate", [](GasSolver& s) { return s.inflow_rate; })
      .def_prop_ro("outflow_rate", [](GasSolver& s) { return s.outflow_rate; })
      .def_prop_ro("storage_rate", [](GasSolver& s) { return s.storage_rate; })
      .def_prop_ro("last_pressure_reports",
                   [](GasSolver& s) {
                     nb::list out;
                     for (const auto& r : s.last_reports) out.append(report_dict(r));
                     return out;
                   })
      .def("face_shape", &GasSolver::face_shape, nb::arg("component"))
      .def_prop_ro("volume_fraction",
                   [](nb::handle h) {
                     auto& s = nb::cast<GasSolver&>(h);
                     return field_view(h, s.volume_fraction, s.layout().n);
                   })
      .def_prop_ro("volume_fraction_next",
                   [](nb::handle h) {
                     auto& s = nb::cast<GasSolver&>(h);
                     return field_view(h, s.volume_fraction_next, s.layout().n);
                   })
      .def_prop_ro("pressure",
                   [](nb::handle h) {
                     auto& s = nb::cast<GasSolver&>(h);
                     return field_view(h, s.pressure, s.layout().n);
                   })
      .def_prop_ro("continuity_residual",
                   [](nb::handle h) {
                     auto& s = nb::cast<GasSolver&>(h);
                     return field_view(h, s.continuity_residual, s.layout().n);
                   })
      .def(
          "superficial_velocity",
          [](nb::handle h, int c) {
            auto& s = nb::cast<GasSolver&>(h);
            if (c < 0 || c > 2) throw std::invalid_argument("component must be 0, 1 or 2");
            return field_view(h, s.superficial_velocity[c], s.face_shape(c));
          },
          nb::arg("component"), "eps u on the faces normal to the component (the state).")
      .def(
          "velocity",
          [](nb::handle h, int c) {
            auto& s = nb::cast<GasSolver&>(h);
            if (c < 0 || c > 2) throw std::invalid_argument("component must be 0, 1 or 2");
            return field_view(h, s.velocity[c], s.face_shape(c));
          },
          nb::arg("component"), "Interstitial u = U / eps_face on the faces (after step/refresh).")
      .def(
          "interphase_force",
          [](nb::handle h, int c) {
            auto& s = nb::cast<GasSolver&>(h);
            if (c < 0 || c > 2) throw std::invalid_argument("component must be 0, 1 or 2");
            return field_view(h, s.interphase_force[c], s.face_shape(c));
          },
          nb::arg("component"), "F_inter of Eq. 2 on the faces [N/m^3]; subtracted.")
      .def(
          "interphase_coefficient",
          [](nb::handle h, int c) {
            auto& s = nb::cast<GasSolver&>(h);
            if (c < 0 || c > 2) throw std::invalid_argument("component must be 0, 1 or 2");
            return field_view(h, s.interphase_coefficient[c], s.face_shape(c));
          },
          nb::arg("component"),
          "K [kg/m^3/s] of the implicit exchange part: the gas feels F_inter = interphase_force + K u.")
      .def("compute_stress_divergence", &GasSolver::compute_stress_divergence,
           nb::call_guard<nb::gil_scoped_release>(),
           "Fill stress_divergence with div(tau) = -grad p + div(sigma) on the interior faces.")
      .def(
          "stress_divergence",
          [](nb::handle h, int c) {
            auto& s = nb::cast<GasSolver&>(h);
            if (c < 0 || c > 2) throw std::invalid_argument("component must be 0, 1 or 2");
            return field_view(h, s.stress_divergence[c], s.face_shape(c));
          },
          nb::arg("component"), "div(tau) on the faces [N/m^3] (see compute_stress_divergence).");
}

}  // namespace fluidbed::bindings
