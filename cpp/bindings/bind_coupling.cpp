// Python view of the particle -> gas coupling: the mollifier of Eqs. 17-19.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/array.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>

#include <chrono>
#include <stdexcept>
#include <string>
#include <vector>

#include "bindings/register.hpp"
#include "coupling/mollifier.hpp"

namespace nb = nanobind;

namespace fluidbed::bindings {

namespace {

using Positions = nb::ndarray<const double, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using Scalars = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using Point = nb::ndarray<const double, nb::shape<3>, nb::device::cpu>;

// (n, 3) row-major -> component-major, the particle store's layout.
std::vector<double> component_major_k(const Positions& a, std::size_t k, const char* name) {
  if (a.shape(1) != k) throw std::invalid_argument(std::string(name) + " must have shape (n, " + std::to_string(k) + ")");
  const auto n = a.shape(0);
  std::vector<double> out(k * n);
  for (std::size_t p = 0; p < n; ++p)
    for (std::size_t d = 0; d < k; ++d) out[d * n + p] = a(p, d);
  return out;
}

std::vector<double> component_major(const Positions& a, const char* name) {
  if (a.shape(1) != 3) throw std::invalid_argument(std::string(name) + " must have shape (n, 3)");
  const auto n = a.shape(0);
  std::vector<double> out(3 * n);
  for (std::size_t p = 0; p < n; ++p)
    for (int d = 0; d < 3; ++d) out[d * n + p] = a(p, d);
  return out;
}

nb::ndarray<nb::numpy, double> owned(std::vector<double>&& data, std::vector<std::size_t> shape,
                                     std::vector<std::int64_t> strides) {
  auto* heap = new std::vector<double>(std::move(data));
  nb::capsule owner(heap, [](void* p) noexcept { delete static_cast<std::vector<double>*>(p); });
  return nb::ndarray<nb::numpy, double>(heap->data(), shape.size(), shape.data(), owner,
                                        strides.data());
}

MollifierKernel kernel_named(const std::string& name) {
  if (name == "tensor") return MollifierKernel::tensor;
  if (name == "radial") return MollifierKernel::radial;
  throw std::invalid_argument("kernel must be 'tensor' or 'radial', got '" + name + "'");
}

MollifierSettings settings_from(int table_intervals, int outer_points, int outer_subintervals,
                                int inner_points, int mirror = -1, const std::string& kernel = "tensor") {
  MollifierSettings s;
  s.kernel = kernel_named(kernel);
  s.mirror = mirror;
  s.table_intervals = table_intervals;
  s.outer_points = outer_points;
  s.outer_subintervals = outer_subintervals;
  s.inner_points = inner_points;
  return s;
}

}  // namespace

void bind_coupling(nb::module_& m) {
  nb::class_<Mollifier>(m, "Mollifier",
                        "Particle -> gas mollification with the kernel of Eq. 17 and the exactly "
                        "normalised Gauss-quadrature weights of Eqs. 18-19.")
      .def(
          "__init__",
          [](Mollifier* self, std::array<std::int64_t, 3> cells, std::array<double, 3> lo,
             std::array<double, 3> length, std::array<bool, 3> periodic, double kernel_width,
             int table_intervals, int outer_points, int outer_subintervals, int inner_points,
             int mirror, const std::string& kernel) {
            Grid grid{Box{lo, length, periodic}, cells};
            const MollifierSettings settings =
                settings_from(table_intervals, outer_points, outer_subintervals, inner_points, mirror, kernel);
            nb::gil_scoped_release release;
            new (self) Mollifier(grid, kernel_width, settings);
          },
          nb::arg("cells"), nb::arg("lo"), nb::arg("length"), nb::arg("periodic"),
          nb::arg("kernel_width") = 0.0, nb::arg("table_intervals") = 0, nb::arg("outer_points") = 4,
          nb::arg("outer_subintervals") = 2, nb::arg("inner_points") = 8, nb::arg("mirror") = -1,
          nb::arg("kernel") = "tensor")
      .def(
          "scatter",
          [](const Mollifier& self, Positions position, Scalars quantity) {
            const auto n = static_cast<index_t>(position.shape(0));
            if (static_cast<index_t>(quantity.shape(0)) != n)
              throw std::invalid_argument("quantity must have shape (n,) matching position");
            std::vector<double> x = component_major(position, "position");
            const auto& c = self.grid().cells;
            std::vector<double> out(static_cast<std::size_t>(self.grid().cell_count()));
            {
              nb::gil_scoped_release release;
              self.scatter(n, x.data(), n, quantity.data(), out.data());
            }
            return owned(std::move(out),
                         {std::size_t(c[0]), std::size_t(c[1]), std::size_t(c[2])},
                         {c[1] * c[2], c[2], 1});
          },
          nb::arg("position"), nb::arg("quantity"),
          "Per-unit-volume field sum_p gamma_pc q_p / V_c, shape cells.")
      .def(
          "scatter5",
          [](const Mollifier& self, Positions position, Positions quantity) {
            const auto n = static_cast<index_t>(position.shape(0));
            if (static_cast<index_t>(quantity.shape(0)) != n)
              throw std::invalid_argument("quantity must have shape (n, 5) matching position");
            std::vector<double> x = component_major(position, "position");
            std::vector<double> q = component_major_k(quantity, 5, "quantity");
            const auto& c = self.grid().cells;
            const index_t cells = self.grid().cell_count();
            std::vector<double> out(static_cast<std::size_t>(5 * cells));
            {
              nb::gil_scoped_release release;
              self.scatter5(n, x.data(), n, q.data(), out.data());
            }
            return owned(std::move(out),
                         {std::size_t(c[0]), std::size_t(c[1]), std::size_t(c[2]), 5},
                         {c[1] * c[2], c[2], 1, cells});
          },
          nb::arg("position"), nb::arg("quantity"),
          "Five components at once (shared weights): quantity (n, 5) -> field of shape cells + (5,).")
      .def(
          "scatter3",
          [](const Mollifier& self, Positions position, Positions quantity) {
            const auto n = static_cast<index_t>(position.shape(0));
            if (static_cast<index_t>(quantity.shape(0)) != n)
              throw std::invalid_argument("quantity must have shape (n, 3) matching position");
            std::vector<double> x = component_major(position, "position");
            std::vector<double> q = component_major(quantity, "quantity");
            const auto& c = self.grid().cells;
            const index_t cells = self.grid().cell_count();
            std::vector<double> out(static_cast<std::size_t>(3 * cells));
            {
              nb::gil_scoped_release release;
              self.scatter3(n, x.data(), n, q.data(), out.data());
            }
            // Stored component-major; seen as cells + (3,) through strides.
            return owned(std::move(out),
                         {std::size_t(c[0]), std::size_t(c[1]), std::size_t(c[2]), 3},
                         {c[1] * c[2], c[2], 1, cells});
          },
          nb::arg("position"), nb::arg("quantity"),
          "Three components at once: quantity (n, 3) -> field of shape cells + (3,).")
      .def(
          "weights",
          [](const Mollifier& self, Point point, bool direct, int outer_points,
             int outer_subintervals, int inner_points) {
            const double x[3] = {point(0), point(1), point(2)};
            std::vector<std::int64_t> cell;
            std::vector<double> gamma;
            const MollifierSettings q = settings_from(0, outer_points, outer_subintervals,
                                                      inner_points);
            self.weights(x, direct, outer_points > 0 ? &q : nullptr, cell, gamma);
            const auto& c = self.grid().cells;
            auto* ijk = new std::int64_t[3 * cell.size()];
            for (std::size_t r = 0; r < cell.size(); ++r) {
              ijk[3 * r] = cell[r] / (c[1] * c[2]);
              ijk[3 * r + 1] = (cell[r] / c[2]) % c[1];
              ijk[3 * r + 2] = cell[r] % c[2];
            }
            nb::capsule owner(ijk, [](void* p) noexcept { delete[] static_cast<std::int64_t*>(p); });
            auto indices = nb::ndarray<nb::numpy, std::int64_t>(ijk, {cell.size(), 3}, owner);
            const std::size_t m = gamma.size();
            return nb::make_tuple(indices, owned(std::move(gamma), {m}, {1}));
          },
          nb::arg("point"), nb::arg("direct") = false, nb::arg("outer_points") = 0,
          nb::arg("outer_subintervals") = 2, nb::arg("inner_points") = 8,
          "Weights of one particle: (indices (m, 3), gamma (m,)). direct=True integrates at the "
          "exact position (outer_points > 0 sets the quadrature, else the table's).")
      .def(
          "time_scatter",
          [](const Mollifier& self, Positions position, Positions quantity, int components,
             int repeats) {
            const auto n = static_cast<index_t>(position.shape(0));
            std::vector<double> x = component_major(position, "position");
            std::vector<double> q = component_major_k(quantity, components == 5 ? 5 : 3, "quantity");
            std::vector<double> out(static_cast<std::size_t>(5 * self.grid().cell_count()));
            nb::gil_scoped_release release;
            const auto start = std::chrono::steady_clock::now();
            for (int r = 0; r < repeats; ++r) {
              if (components == 5)
                self.scatter5(n, x.data(), n, q.data(), out.data());
              else if (components == 3)
                self.scatter3(n, x.data(), n, q.data(), out.data());
              else
                self.scatter(n, x.data(), n, q.data(), out.data());
            }
            return std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
                       .count() / repeats;
          },
          nb::arg("position"), nb::arg("quantity"), nb::arg("components") = 1,
          nb::arg("repeats") = 3,
          "Seconds per scatter (components=1, quantity[:, 0]), scatter3 or scatter5 (quantity (n, 5)), layout conversion "
          "excluded.")
      .def(
          "time_direct",
          [](const Mollifier& self, Positions position) {
            std::vector<std::int64_t> cell;
            std::vector<double> gamma;
            const auto n = position.shape(0);
            const auto start = std::chrono::steady_clock::now();
            for (std::size_t p = 0; p < n; ++p) {
              const double x[3] = {position(p, 0), position(p, 1), position(p, 2)};
              self.weights(x, true, nullptr, cell, gamma);
            }
            return std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
                       .count() / static_cast<double>(n);
          },
          nb::arg("position"),
          "Seconds per particle to compute its weights directly (one thread): the radial kernel's "
          "quadrature at the exact position, or the tensor kernel's closed form (the same as its scatter's).")
      .def_prop_ro("kernel", [](const Mollifier& self) { return self.tensor() ? "tensor" : "radial"; })
      .def_prop_ro("table_intervals", &Mollifier::table_intervals)
      .def_prop_ro("table_bytes", &Mollifier::table_bytes)
      .def_prop_ro("table_mirrored", &Mollifier::table_mirrored)
      .def_prop_ro("table_build_seconds", &Mollifier::table_build_seconds)
      .def_prop_ro("slot_count", &Mollifier::slot_count)
      .def_prop_ro("cell_volume", &Mollifier::cell_volume)
      .def_prop_ro("kernel_width", &Mollifier::kernel_width);
}

}  // namespace fluidbed::bindings
