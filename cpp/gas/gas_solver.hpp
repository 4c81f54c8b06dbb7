// Gas phase of the paper (Eqs. 1-4, §3.1): constant-density, volume-filtered low-Mach
// Navier-Stokes on a staggered (MAC) grid.
//
// Unknowns: the gas volume fraction eps and the pressure p at cell centres; the superficial
// velocity U = eps u (the projected variable) on the faces, component c on the faces normal to c.
// With constant density, Eq. 1 is  d(eps)/dt + div(U) = 0  and Eq. 2 divided by rho is
//   dU/dt + div(U u) = -grad(p)/rho + div(sigma)/rho + eps g - F_inter/rho,
// where p is not multiplied by eps (F_inter carries V_p div(tau), Eq. 10). Projecting U, not u,
// makes the pressure equation  lap(phi) = rho/dt (div U* + (eps^{n+1} - eps^n)/dt)  a
// constant-coefficient Poisson problem, solved by the FFT or the multigrid-CG solver.
//
// Time advancement: Crank-Nicolson with a fixed number of sub-iterations (the semi-implicit
// Pierce & Moin iteration): each sub-iteration evaluates convection and viscous stress at t^n and
// at the current iterate, forms the residual of the Crank-Nicolson equation, applies the
// approximate Jacobian prod_d (1 - dt/2 nu d2/dx_d2)^-1 (tridiagonal solves along grid lines; or
// the identity when implicit_viscous is off), and projects the predicted U with a pressure
// increment. Two or more sub-iterations give second order in time; the pressure is at
// t^{n+1/2}; eps is at t^n and t^{n+1} (given by the caller).
#pragma once
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "core/field.hpp"
#include "core/grid.hpp"
#include "core/grid_block.hpp"
#include "core/halo.hpp"
#include "poisson/poisson.hpp"

namespace fluidbed {

enum class GasBoundary : std::uint8_t { periodic, inflow, outflow, slip_wall, noslip_wall };
// automatic: fft where it applies, else multigrid, on one rank; on several, fft across ranks
// (poisson/rank_fft_poisson.hpp) where the box is lateral-periodic and cut laterally only,
// else hypre (poisson/hypre_poisson.hpp).
enum class PressureMethod : std::uint8_t { automatic, multigrid, fft, hypre };

struct GasSettings {
  Grid grid;                       // box.periodic must agree with the boundary kinds below
  std::array<GasBoundary, 3> lo{GasBoundary::inflow, GasBoundary::periodic, GasBoundary::periodic};
  std::array<GasBoundary, 3> hi{GasBoundary::outflow, GasBoundary::periodic, GasBoundary::periodic};
  double density = 1.13;           // rho_f [kg/m^3] (Table 1, as the case schema)
  double viscosity = 1.77e-5;      // mu [Pa s] (Table 1)
  std::array<double, 3> gravity{-9.81, 0.0, 0.0};  // [m/s^2]
  double inflow_velocity = 0.0;    // superficial velocity eps u through the x = lo face [m/s]
  int sub_iterations = 2;
  // Approximate Jacobian of the sub-iterations: the factorised viscous operator (semi-implicit,
  // lifts the viscous time-step limit) or the identity (explicit evaluation).
  bool implicit_viscous = true;
  PressureMethod pressure_method = PressureMethod::automatic;
  double pressure_tolerance = 1e-10;
  int pressure_max_iterations = 200;

  void validate() const;  // throws std::invalid_argument naming the setting
};

class GasSolver {
 public:
  // block: this rank's block of the grid (core/grid_block.hpp; a RankBlock on several ranks,
  // collective then); none: the whole grid on this process. Fields live on the block's layout.
  explicit GasSolver(const GasSettings& settings, std::unique_ptr<GridBlock> block = nullptr);
  ~GasSolver();

  // One time step of size dt from eps^n = volume_fraction to eps^{n+1} = volume_fraction_next
  // (left unchanged: a fixed field needs no action), with interphase_force held over the step.
  void step(double dt);
  // Recompute the interstitial velocity and the ghosts after the caller edited U or eps.
  void refresh();
  // The inflow's superficial velocity from the next step on (an inlet ramp, CoupledStep).
  void set_inflow_velocity(double velocity) { settings_.inflow_velocity = velocity; }
  // The same at once: the inflow faces take it now (a ramp's start, before any step reads them).
  void begin_inflow(double velocity);
  // Interstitial velocity averaged to cell centres, out[(i*n1 + j)*n2 + k)*3 + c].
  void cell_velocity(double* out) const;
  // div(tau) = -grad p + div(sigma) [N/m^3] on the interior faces (zero on boundary faces), from
  // the current velocity and pressure: the resolved stress a particle feels, V_p div(tau) (Eq. 10).
  void compute_stress_divergence();

  const GasSettings& settings() const { return settings_; }
  const Layout& layout() const { return layout_; }
  const GridBlock& block() const { return *block_; }
  const PoissonSolver& pressure_solver() const { return *poisson_; }
  // Number of faces of component c along each direction that this block holds (n_c + 1 along c
  // when the block's high side along c is a wall: the boundary face).
  std::array<index_t, 3> face_shape(int c) const;

  Field volume_fraction, volume_fraction_next, pressure;
  std::array<Field, 3> superficial_velocity;  // U = eps u, the state
  std::array<Field, 3> velocity;              // u = U / eps_face at t^{n+1}
  std::array<Field, 3> interphase_force;      // F_inter of Eq. 2 [N/m^3], subtracted
  // Linear part of the exchange, F_inter = interphase_force + K u (K [kg/m^3/s] >= 0: the drag
  // coefficients of the particles), treated implicitly so that dense beds stay stable when the
  // gas step exceeds the drag relaxation time rho eps / K.
  std::array<Field, 3> interphase_coefficient;
  Field continuity_residual;                  // (eps^{n+1}-eps^n)/dt + div U^{n+1} of the last step
  std::array<Field, 3> stress_divergence;     // div(tau) on the faces, see compute_stress_divergence

  double time = 0.0;
  std::int64_t step_count = 0;
  std::vector<SolveReport> last_reports;      // one per sub-iteration of the last step
  double inflow_rate = 0.0, outflow_rate = 0.0, storage_rate = 0.0;  // [m^3/s] of the last step

 private:
  GasSettings settings_;
  std::unique_ptr<GridBlock> block_;
  Layout layout_;
  PoissonSpec pressure_spec_;
  std::unique_ptr<PoissonSolver> poisson_;
  HaloRules scalar_rules_;
  std::array<HaloRules, 3> velocity_rules_;
  std::array<double, 3> h_{1.0, 1.0, 1.0};
  std::array<Field, 3> eps_face_old_, eps_face_new_, U_old_, terms_old_, terms_;
  Field phi_, rhs_;

  struct LineFactors {
    bool active = false, cyclic = false;
    index_t n = 0, first = 0;
    double a = 0.0, ratio = 0.0, correction = 0.0;
    std::vector<double> cprime, inv_denominator, z;
  };
  std::array<std::array<LineFactors, 3>, 3> implicit_;  // [component][direction]
  double implicit_dt_ = -1.0;
  LineShare lines_;  // whole lines along a cut direction, for implicit_solve
  void build_implicit(double dt);
  void implicit_solve(int c, int d, double* x);
  void whole_line_solve(const LineFactors& f, int d, double* x, const std::array<index_t, 3>& begin,
                        const std::array<index_t, 3>& count);
  std::unique_ptr<PoissonSolver> make_hypre() const;
  std::unique_ptr<PoissonSolver> make_rank_fft() const;
  bool rank_fft_applies() const;
  void face_fractions(const Field& eps, std::array<Field, 3>& out);
  void interstitial(const std::array<Field, 3>& eps_face);
  void explicit_terms(std::array<Field, 3>& out);
  void set_boundary_faces();
  void fill(double* field, const HaloRules& rules) const { block_->fill(field, rules); }
  // First solved face of component c along c on this block: 1 after a wall (the boundary face
  // is prescribed), 0 after a seam or a periodic side.
  index_t first_solved(int c) const { return block_->wall(c, false) ? 1 : 0; }
  double velocity_scale() const;
};

}  // namespace fluidbed
