#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/array.h>

#include <stdexcept>

#include "bindings/register.hpp"
#include "core/allocation_count.hpp"
#include "core/block_halo.hpp"
#include "core/communication_clock.hpp"
#include "core/decomposition.hpp"
#include "core/parallel.hpp"

namespace nb = nanobind;

namespace fluidbed::bindings {

namespace {
const char* side_name(SideKind k) {
  return k == SideKind::wall ? "wall" : (k == SideKind::periodic ? "periodic" : "neighbor");
}
}  // namespace

void bind_core(nb::module_& m) {
  m.def("max_threads", &max_threads, "Number of OpenMP threads the core uses.");
  m.def("heap_allocations", &heap_allocations,
        "How many times the core has allocated with operator new (std::vector growth included).");
  m.def("set_threads", &set_threads, nb::arg("n"), "Set the number of OpenMP threads.");
  m.def("grid_communication_seconds", [] { return grid_communication_seconds(); },
        "Seconds this process has spent in the grid's MPI calls (halo fills and folds, line "
        "redistributions, the FFT's transposes, global sums; waits for slower ranks included).");

  nb::class_<Decomposition>(m, "Decomposition",
                            "The grid cut into px x py x pz blocks, one per rank (cpp/core/decomposition.hpp).")
      .def(nb::init<>())
      .def("__init__",
           [](Decomposition* self, std::array<index_t, 3> cells, std::array<int, 3> blocks, std::array<bool, 3> periodic) {
             new (self) Decomposition{cells, blocks, periodic};
           },
           nb::arg("cells"), nb::arg("blocks"), nb::arg("periodic"))
      .def_ro("cells", &Decomposition::cells)
      .def_ro("blocks", &Decomposition::blocks)
      .def_ro("periodic", &Decomposition::periodic)
      .def_prop_ro("rank_count", &Decomposition::rank_count)
      .def_prop_ro("seam_faces", &Decomposition::seam_faces, "Cell faces on rank seams (per ghost layer and field).")
      .def("coordinates", &Decomposition::coordinates, nb::arg("rank"))
      .def("rank_at", &Decomposition::rank_at, nb::arg("coordinates"))
      .def("cell_range", [](const Decomposition& d, int rank) {
        const auto c = d.coordinates(rank);
        std::array<std::array<index_t, 2>, 3> out{};
        for (int k = 0; k < 3; ++k) out[k] = {d.first_cell(k, c[k]), d.end_cell(k, c[k])};
        return out;
      }, nb::arg("rank"), "[first, end) cell indices of the rank's block along x, y, z.")
      .def("side", [](const Decomposition& d, int rank, int axis, bool high) { return side_name(d.side(rank, axis, high)); },
           nb::arg("rank"), nb::arg("axis"), nb::arg("high"))
      .def("neighbor", &Decomposition::neighbor, nb::arg("rank"), nb::arg("axis"), nb::arg("high"),
           "The rank across a side: itself for its own periodic image, -1 for a wall.")
      .def("owner_of_cell", &Decomposition::owner_of_cell, nb::arg("cell"));
#ifdef FLUIDBED_WITH_MPI
  m.attr("with_mpi") = true;
  using Block = nb::ndarray<double, nb::numpy, nb::c_contig, nb::ndim<3>>;
  auto checked = [](const BlockHalo& h, Block& field) {
    const Layout& L = h.layout();
    if (field.shape(0) != static_cast<std::size_t>(L.e[0]) || field.shape(1) != static_cast<std::size_t>(L.e[1]) ||
        field.shape(2) != static_cast<std::size_t>(L.e[2]))
      throw std::invalid_argument("the field must have the block's shape with its ghost layer (BlockHalo.shape)");
    return field.data();
  };
  nb::class_<BlockHalo>(m, "BlockHalo", "Halo exchange of one rank's block over MPI (cpp/core/block_halo.hpp).")
      .def("__init__",
           [](BlockHalo* self, const Decomposition& d, int rank, int fortran_comm) {
             new (self) BlockHalo(d, rank, MPI_Comm_f2c(fortran_comm));
           },
           nb::arg("decomposition"), nb::arg("rank"), nb::arg("comm"),
           "comm: the communicator's Fortran handle (mpi4py: comm.py2f()).")
      .def_prop_ro("shape", [](const BlockHalo& h) { return h.layout().e; }, "The block's cells with ghosts.")
      .def("fill", [=](const BlockHalo& h, Block field) { h.fill(checked(h, field)); }, nb::arg("field"))
      .def("fold", [=](const BlockHalo& h, Block field) { h.fold(checked(h, field)); }, nb::arg("field"));
#else
  m.attr("with_mpi") = false;
#endif
  m.def("choose_decomposition", &choose_decomposition, nb::arg("cells"), nb::arg("periodic"), nb::arg("ranks"),
        nb::arg("min_cells") = 2, "The split into `ranks` blocks with the fewest seam faces.");
}

}  // namespace fluidbed::bindings
