// Python view of the particle solver. Particle arrays are exposed as numpy arrays that alias
// the core's storage (no copy): (n, 3) for vectors through strides over the component-major
// buffers, (n,) for scalars.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/array.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "bindings/register.hpp"
#include "particles/dem_solver.hpp"
#include "particles/rank_exchange.hpp"

namespace nb = nanobind;

namespace fluidbed::bindings {

namespace {

using Vectors = nb::ndarray<const double, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using Scalars = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using Ids = nb::ndarray<const std::int64_t, nb::ndim<1>, nb::c_contig, nb::device::cpu>;

Integrator integrator_from(const std::string& name) {
  if (name == "rk2") return Integrator::rk2_midpoint;
  if (name == "verlet") return Integrator::velocity_verlet;
  throw std::invalid_argument("integrator must be 'rk2' or 'verlet', got '" + name + "'");
}

ParticleStore store_from(Vectors position, Vectors velocity, Scalars radius,
                         Scalars inverse_mass, Ids id) {
  const auto n = static_cast<index_t>(position.shape(0));
  if (position.shape(1) != 3 || velocity.shape(0) != position.shape(0) || velocity.shape(1) != 3 ||
      radius.shape(0) != position.shape(0) || inverse_mass.shape(0) != position.shape(0) ||
      id.shape(0) != position.shape(0))
    throw std::invalid_argument("particle arrays must be (n, 3) and (n,) with the same n");
  ParticleStore store;
  store.resize(n);
  for (index_t i = 0; i < n; ++i) {
    for (int d = 0; d < 3; ++d) {
      store.position[d * n + i] = position(i, d);
      store.velocity[d * n + i] = velocity(i, d);
    }
    store.radius[i] = radius(i);
    store.inverse_mass[i] = inverse_mass(i);
    store.id[i] = id(i);
  }
  return store;
}

template <class T>
nb::ndarray<nb::numpy, T> vector_view(DemSolver& self, std::vector<T>& data) {
  const auto n = data.empty() ? std::size_t(0) : static_cast<std::size_t>(self.particles().count);
  return nb::ndarray<nb::numpy, T>(data.data(), {n, 3}, nb::find(&self),
                                   {1, static_cast<std::int64_t>(n)});
}

template <class T>
nb::ndarray<nb::numpy, T> scalar_view(DemSolver& self, std::vector<T>& data) {
  return nb::ndarray<nb::numpy, T>(data.data(), {data.size()}, nb::find(&self));
}

nb::ndarray<nb::numpy, double> copy_series(const std::vector<double>& series) {
  auto* data = new double[series.size()];
  std::copy(series.begin(), series.end(), data);
  nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<double*>(p); });
  return nb::ndarray<nb::numpy, double>(data, {series.size()}, owner);
}

}  // namespace

std::unique_ptr<ParticleExchange> exchange_for(const Decomposition* decomposition, int fortran_comm, const Box& box) {
  if (decomposition == nullptr) return nullptr;
#ifdef FLUIDBED_WITH_MPI
  MPI_Comm comm = MPI_Comm_f2c(fortran_comm);
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  return std::make_unique<RankExchange>(*decomposition, box, rank, comm);
#else
  (void)fortran_comm, (void)box;
  throw std::invalid_argument("this build has no MPI: a decomposition cannot be run");
#endif
}

void bind_particles(nb::module_& m) {
  m.def("particle_owners", [](const Decomposition& dec, std::array<double, 3> lo, std::array<double, 3> length,
                              std::array<bool, 3> periodic, Vectors position) {
    const Box box{lo, length, periodic};
    const auto n = position.shape(0);
    auto* owner = new std::int32_t[n];
    for (std::size_t i = 0; i < n; ++i) {
      const double x[3] = {position(i, 0), position(i, 1), position(i, 2)};
      owner[i] = owner_of_centre(dec, box, x);
    }
    nb::capsule keep(owner, [](void* p) noexcept { delete[] static_cast<std::int32_t*>(p); });
    return nb::ndarray<nb::numpy, std::int32_t>(owner, {n}, keep);
  }, nb::arg("decomposition"), nb::arg("lo"), nb::arg("length"), nb::arg("periodic"), nb::arg("position"),
     "The rank owning each centre: the block of the gas cell it lies in (folded into the box).");

  nb::class_<DemSolver>(m, "DemSolver", "Soft-sphere particle solver (paper §2.2, §2.4)")
      .def(
          "__init__",
          [](DemSolver* self, std::array<double, 3> lo, std::array<double, 3> length,
             std::array<bool, 3> periodic, std::array<double, 3> gravity, double stiffness,
             double restitution, double force_range, double time_step, double skin,
             const std::string& integrator, std::int64_t sort_interval, Vectors position,
             Vectors velocity, Scalars radius, Scalars inverse_mass, Ids id, double max_overlap_ratio,
             const Decomposition* decomposition, int fortran_comm, double friction, double wall_friction,
             double tangential_stiffness, double tangential_restitution, double rolling_friction,
             double wall_rolling_friction, double rolling_damping, const std::string& contact_law,
             double young_modulus, double poisson_ratio) {
            if (!(restitution > 0.0 && restitution < 1.0))
              throw std::invalid_argument("restitution must lie in (0, 1)");
            DemSettings s;
            s.box = Box{lo, length, periodic};
            s.gravity = gravity;
            s.contact = SpringDashpot{stiffness, SpringDashpot::damping_factor_for(restitution),
                                      force_range};
            s.time_step = time_step;
            s.skin = skin;
            s.integrator = integrator_from(integrator);
            s.sort_interval = sort_interval;
            s.max_overlap_ratio = max_overlap_ratio;
            if (!(tangential_restitution > 0.0 && tangential_restitution <= 1.0))
              throw std::invalid_argument("tangential_restitution must lie in (0, 1]");
            s.tangential = TangentialSpring{tangential_stiffness, SpringDashpot::damping_factor_for(tangential_restitution),
                                            friction, wall_friction};
            s.rolling = RollingSpring{rolling_friction, wall_rolling_friction, rolling_damping};
            if (contact_law != "linear" && contact_law != "hertz_mindlin")
              throw std::invalid_argument("contact_law must be 'linear' or 'hertz_mindlin', got '" + contact_law + "'");
            s.hertz = contact_law == "hertz_mindlin";
            if (s.hertz) {
              if (!(young_modulus > 0.0 && poisson_ratio > -1.0 && poisson_ratio <= 0.5))
                throw std::invalid_argument("Hertz-Mindlin needs young_modulus > 0 and poisson_ratio in (-1, 0.5]");
              s.hertz_law = HertzMindlin::of(young_modulus, poisson_ratio, restitution);
            }
            new (self) DemSolver(s, store_from(position, velocity, radius, inverse_mass, id),
                                 exchange_for(decomposition, fortran_comm, s.box));
          },
          nb::arg("lo"), nb::arg("length"), nb::arg("periodic"), nb::arg("gravity"),
          nb::arg("stiffness"), nb::arg("restitution"), nb::arg("force_range"),
          nb::arg("time_step"), nb::arg("skin"), nb::arg("integrator"), nb::arg("sort_interval"),
          nb::arg("position"), nb::arg("velocity"), nb::arg("radius"), nb::arg("inverse_mass"),
          nb::arg("id"), nb::arg("max_overlap_ratio") = HUGE_VAL, nb::arg("decomposition") = nb::none(),
          nb::arg("comm") = 0, nb::arg("friction") = 0.0, nb::arg("wall_friction") = 0.0,
          nb::arg("tangential_stiffness") = 0.0, nb::arg("tangential_restitution") = 1.0,
          nb::arg("rolling_friction") = 0.0, nb::arg("wall_rolling_friction") = 0.0, nb::arg("rolling_damping") = 0.3,
          nb::arg("contact_law") = "linear", nb::arg("young_modulus") = 0.0, nb::arg("poisson_ratio") = 0.3,
          "Friction > 0 (particle pairs) or wall_friction > 0 turns on tangential springs of stiffness "
          "tangential_stiffness with the Coulomb limit, and rotation; tangential_restitution sets their "
          "dashpot as restitution sets the normal one (1: none); rolling_friction > 0 (pairs) or "
          "wall_rolling_friction > 0 adds rolling resistance (elastic-plastic spring-dashpot, damping ratio "
          "rolling_damping). contact_law 'hertz_mindlin' replaces the linear springs by Hertz-Mindlin of "
          "young_modulus and poisson_ratio (stiffness and tangential_stiffness are then unused). "
          "With a decomposition (and comm, an mpi4py communicator's py2f()), the particles given are "
          "this rank's own (particle_owners) and the solver exchanges them with the other ranks.")
      .def("advance", &DemSolver::advance, nb::arg("steps"),
           nb::call_guard<nb::gil_scoped_release>(), "Advance by a number of particle steps.")
      .def("load_particles", [](DemSolver& s, Vectors position, Vectors velocity, Vectors force, Scalars radius,
                                Scalars inverse_mass, Ids id, Ids order_key) {
        ParticleStore store = store_from(position, velocity, radius, inverse_mass, id);
        if (force.shape(0) != position.shape(0) || order_key.shape(0) != position.shape(0))
          throw std::invalid_argument("force and order_key must have a row per particle");
        const auto n = static_cast<index_t>(position.shape(0));
        for (index_t i = 0; i < n; ++i)
          for (int d = 0; d < 3; ++d) store.force[d * n + i] = force(i, d);
        store.order_key.assign(order_key.data(), order_key.data() + n);
        s.load_particles(std::move(store));
      }, nb::arg("position"), nb::arg("velocity"), nb::arg("force"), nb::arg("radius"), nb::arg("inverse_mass"),
         nb::arg("id"), nb::arg("order_key"),
         "Replace this rank's particles (a restart on several ranks; rows in the order of their keys); refresh() follows.")
      .def("release_particles", &DemSolver::release_particles,
           "Free this rank's particles before load_particles (the two stores never exist at once).")
      .def("refresh", &DemSolver::refresh,
           "Rebuild neighbour lists after the particle state was overwritten in place.")
      .def_rw("time", &DemSolver::time)
      .def_rw("step", &DemSolver::step)
      .def_prop_ro("count", [](DemSolver& s) { return s.particles().count; },
                   "Rows of the store: the rank's own particles and, on several ranks, ghost copies.")
      .def_prop_ro("owned_count", [](DemSolver& s) { return s.particles().owned_count(); })
      .def_prop_ro("ranks", &DemSolver::ranks)
      .def_prop_ro("exchange_traffic", [](DemSolver& s) {
        const ExchangeTraffic t = s.exchange_traffic();
        nb::dict out;
        out["migrated"] = t.migrated;
        out["ghosts"] = t.ghosts;
        out["refreshed_values"] = t.refreshed_values;
        out["seconds"] = t.seconds;
        out["reduction_seconds"] = t.reduction_seconds;
        return out;
      }, "This rank's exchanges so far: particles migrated, ghost rows received (summed over list builds), "
         "doubles received by ghost refreshes, the seconds spent in them, and the seconds in the step's "
         "reductions across ranks (where a rank waits for the slowest).")
      .def_prop_ro("ghost", [](DemSolver& s) {
        const auto& g = s.particles().ghost;
        const auto n = static_cast<std::size_t>(s.particles().count);
        auto* data = new std::uint8_t[n]();
        std::copy(g.begin(), g.end(), data);
        nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<std::uint8_t*>(p); });
        return nb::ndarray<nb::numpy, std::uint8_t>(data, {n}, owner);
      }, nb::rv_policy::move, "A copy: 1 for the ghost rows (copies of other ranks' particles), 0 for the rank's own.")
      .def_prop_ro("position", [](DemSolver& s) { return vector_view(s, s.particles().position); })
      .def_prop_ro("velocity", [](DemSolver& s) { return vector_view(s, s.particles().velocity); })
      .def_prop_ro("force", [](DemSolver& s) { return vector_view(s, s.particles().force); })
      .def_prop_ro("frictional", &DemSolver::frictional)
      .def_prop_ro("angular_velocity", [](DemSolver& s) { return vector_view(s, s.particles().angular_velocity); },
                   "(n, 3) angular velocities [rad/s] (empty without friction).")
      .def_prop_ro("torque", [](DemSolver& s) { return vector_view(s, s.particles().torque); },
                   "(n, 3) contact torque of the last evaluation [N m] (empty without friction).")
      .def_prop_ro("wall_roll", [](DemSolver& s) {
        auto& data = s.particles().wall_roll;
        const auto n = static_cast<std::size_t>(s.particles().count);
        return nb::ndarray<nb::numpy, double>(data.data(), {data.empty() ? 0 : n, data.empty() ? 0 : std::size_t(wall_springs)},
                                              nb::find(&s), {1, static_cast<std::int64_t>(n)});
      }, "(n, 18) rolling springs against the walls [rad], laid out as wall_shear (empty without rolling resistance).")
      .def_prop_ro("rolling", [](DemSolver& s) { return s.settings().rolling.active(); })
      .def_prop_ro("wall_shear", [](DemSolver& s) {
        auto& data = s.particles().wall_shear;
        const auto n = static_cast<std::size_t>(s.particles().count);
        return nb::ndarray<nb::numpy, double>(data.data(), {data.empty() ? 0 : n, data.empty() ? 0 : std::size_t(wall_springs)},
                                              nb::find(&s), {1, static_cast<std::int64_t>(n)});
      }, "(n, 18) tangential springs against the walls [m]: x, y, z of side 2 d (low end of direction d) "
         "and 2 d + 1 (high end), in that order (empty without friction).")
      .def("pair_springs", [](DemSolver& s) {
        const std::vector<PairSpring> springs = s.pair_springs();
        const std::size_t m = springs.size();
        auto* ids = new std::int64_t[2 * m];
        auto* xi = new double[3 * m];
        auto* roll = new double[3 * m];
        for (std::size_t k = 0; k < m; ++k) {
          ids[2 * k] = springs[k].low_id;
          ids[2 * k + 1] = springs[k].high_id;
          for (int d = 0; d < 3; ++d) xi[3 * k + d] = springs[k].xi[d], roll[3 * k + d] = springs[k].roll[d];
        }
        nb::capsule own_ids(ids, [](void* p) noexcept { delete[] static_cast<std::int64_t*>(p); });
        nb::capsule own_xi(xi, [](void* p) noexcept { delete[] static_cast<double*>(p); });
        nb::capsule own_roll(roll, [](void* p) noexcept { delete[] static_cast<double*>(p); });
        return nb::make_tuple(nb::ndarray<nb::numpy, std::int64_t>(ids, {m, 2}, own_ids),
                              nb::ndarray<nb::numpy, double>(xi, {m, 3}, own_xi),
                              nb::ndarray<nb::numpy, double>(roll, {m, 3}, own_roll));
      }, "(ids (m, 2), xi (m, 3), roll (m, 3)): the tangential [m] and rolling [rad] springs of the pairs in "
         "contact, by (lower id, higher id), as seen from the lower id.")
      .def("load_pair_springs", [](DemSolver& s, nb::ndarray<const std::int64_t, nb::ndim<2>, nb::c_contig, nb::device::cpu> ids,
                                   Vectors xi, Vectors roll) {
        if (ids.shape(0) != xi.shape(0) || ids.shape(0) != roll.shape(0) ||
            (ids.shape(0) > 0 && (ids.shape(1) != 2 || xi.shape(1) != 3 || roll.shape(1) != 3)))
          throw std::invalid_argument("pair springs must be ids (m, 2), xi (m, 3) and roll (m, 3)");
        std::vector<PairSpring> springs(ids.shape(0));
        for (std::size_t k = 0; k < springs.size(); ++k)
          springs[k] = {ids(k, 0), ids(k, 1), {xi(k, 0), xi(k, 1), xi(k, 2)}, {roll(k, 0), roll(k, 1), roll(k, 2)}};
        s.load_pair_springs(std::move(springs));
      }, nb::arg("ids"), nb::arg("xi"), nb::arg("roll"), "A checkpoint's pair springs, taken up at the next refresh().")
      .def_prop_ro("radius", [](DemSolver& s) { return scalar_view(s, s.particles().radius); })
      .def_prop_ro("inverse_mass",
                   [](DemSolver& s) { return scalar_view(s, s.particles().inverse_mass); })
      .def_prop_ro("id", [](DemSolver& s) { return scalar_view(s, s.particles().id); })
      .def_prop_ro("mean_diameter", [](DemSolver& s) { return scalar_view(s, s.particles().fluid.mean_diameter); },
                   "A coupled polydisperse bed: the local Sauter mean diameter at each particle, sampled at the "
                   "start of the last gas step (empty otherwise).")
      .def_prop_ro("fluid_velocity", [](DemSolver& s) { return vector_view(s, s.particles().fluid.velocity); },
                   "A coupled bed: the interstitial gas velocity sampled at each particle at the start of the "
                   "last gas step, (n, 3).")
      .def_prop_ro("fluid_volume_fraction",
                   [](DemSolver& s) { return scalar_view(s, s.particles().fluid.volume_fraction); },
                   "A coupled bed: eps_f sampled at each particle at the start of the last gas step.")
      .def_prop_ro("drag_coefficient",
                   [](DemSolver& s) { return scalar_view(s, s.particles().fluid.drag_coefficient_now); },
                   "A coupled bed: each particle's drag coefficient beta [kg/s] of its latest evaluation.")
      .def_prop_ro("order_key", [](DemSolver& s) { return scalar_view(s, s.particles().order_key); },
                   "Several ranks: each row's key in the common storage order (empty on one rank).")
      .def_prop_ro("time_step", [](DemSolver& s) { return s.settings().time_step; })
      .def_prop_ro("stiffness", [](DemSolver& s) { return s.settings().contact.stiffness; })
      .def_prop_ro("damping_factor",
                   [](DemSolver& s) { return s.settings().contact.damping_factor; })
      .def_prop_rw(
          "displacement_bound", [](DemSolver& s) { return s.schedule().displacement_bound; },
          [](DemSolver& s, double v) { s.schedule().displacement_bound = v; })
      .def_prop_rw(
          "list_frame_velocity", [](DemSolver& s) { return s.schedule().frame_velocity; },
          [](DemSolver& s, std::array<double, 3> v) { s.schedule().frame_velocity = v; },
          "Velocity of the frame in which the neighbour lists' travel bound is measured [m/s].")
      .def_prop_rw(
          "steps_since_sort", [](DemSolver& s) { return s.schedule().steps_since_sort; },
          [](DemSolver& s, std::int64_t v) { s.schedule().steps_since_sort = v; })
      .def_prop_ro("list_builds", [](DemSolver& s) { return s.schedule().builds; })
      .def_prop_ro("sorts", [](DemSolver& s) { return s.schedule().sorts; })
      .def_prop_ro("list_build_seconds", [](DemSolver& s) { return s.schedule().build_seconds; })
      .def_prop_ro("neighbor_entries", &DemSolver::neighbor_entries)
      .def_prop_ro("memory_bytes", &DemSolver::memory_bytes)
      .def("kinetic_energy", &DemSolver::kinetic_energy)
      .def("neighbor_list", [](DemSolver& s) {
        const auto& list = s.neighbor_list();
        auto copy = [](const auto& v) {
          using T = typename std::decay_t<decltype(v)>::value_type;
          auto* data = new T[v.size()];
          std::copy(v.begin(), v.end(), data);
          nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<T*>(p); });
          return nb::ndarray<nb::numpy, T>(data, {v.size()}, owner);
        };
        std::vector<std::int32_t> partner;
        std::vector<std::uint8_t> image;
        list.gather_entries(partner, image);
        return nb::make_tuple(copy(list.row_start), copy(partner), copy(image));
      }, "Copies of the half neighbour list (row_start, partner, image): row i lists its partners j > i, "
         "rows in storage order; image k_d in {-1, 0, 1} is coded 9 (k_x + 1) + 3 (k_y + 1) + k_z + 1 "
         "and places the partner at x_j + k L.")
      .def_prop_ro("health", [](DemSolver& s) { return health_tuple(s.health()); },
                   "(issue, step, value) of the first failed step; issue 'none' while all is well.")
      .def("step_diagnostics", [](DemSolver& s) {
        const auto& d = s.diagnostics();
        nb::dict out;
        out["time"] = copy_series(d.time);
        out["kinetic_energy"] = copy_series(d.kinetic_energy);
        out["max_overlap_ratio"] = copy_series(d.max_overlap_ratio);
        out["max_cfl"] = copy_series(d.max_cfl);
        return out;
      }, "Per-step records of the last advance() call.");
}

}  // namespace fluidbed::bindings
