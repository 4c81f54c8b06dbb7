#include "poisson/hypre_poisson.hpp"
#include "core/communication_clock.hpp"

#if defined(FLUIDBED_WITH_MPI) && defined(FLUIDBED_WITH_HYPRE)
#include <HYPRE_struct_ls.h>
#include <_hypre_struct_mv.h>  // hypre_StructInnerProd, hypre_StructAxpy: the projection below

#include <cmath>
#include <mutex>
#include <stdexcept>

namespace fluidbed {

namespace {

// hypre reports failures through return codes; a failed set-up call is a bug or a bad input,
// never something to run on from.
void check(HYPRE_Int code, const char* call) {
  if (code == 0) return;
  char text[256] = {0};
  HYPRE_DescribeError(code, text);
  HYPRE_ClearAllErrors();
  throw std::runtime_error(std::string("HyprePoisson: ") + call + " failed: " + text);
}

const char* direction_name(int d) { return d == 0 ? "x" : (d == 1 ? "y" : "z"); }

// The checks every rank makes alike (all but the rank's own depend on shared inputs only), so
// that all ranks throw together instead of some entering hypre's collectives alone.
void validate(const PoissonSpec& spec, const Decomposition& dec, int rank, MPI_Comm comm) {
  spec.validate();
  int size = 0, me = -1;
  MPI_Comm_size(comm, &size);
  MPI_Comm_rank(comm, &me);
  if (size != dec.rank_count())
    throw std::invalid_argument("HyprePoisson: the communicator has " + std::to_string(size) +
                                " ranks but the decomposition has " + std::to_string(dec.rank_count()) +
                                " blocks; they must be equal");
  if (rank != me)
    throw std::invalid_argument("HyprePoisson: rank " + std::to_string(rank) + " is not this process's rank " +
                                std::to_string(me) + " in the communicator");
  bool any_active = false;
  for (int d = 0; d < 3; ++d) {
    const std::string dir = direction_name(d);
    if (dec.cells[d] != spec.cells[d])
      throw std::invalid_argument("HyprePoisson: the decomposition has " + std::to_string(dec.cells[d]) +
                                  " cells along " + dir + " but the Poisson spec " + std::to_string(spec.cells[d]));
    if (dec.blocks[d] < 1)
      throw std::invalid_argument("HyprePoisson: blocks along " + dir + " is " + std::to_string(dec.blocks[d]) +
                                  "; it must be >= 1");
    if (spec.cells[d] == 1) {
      if (dec.blocks[d] != 1)
        throw std::invalid_argument("HyprePoisson: " + std::to_string(dec.blocks[d]) + " blocks along " + dir +
                                    ", which holds a single cell; only 1 is allowed");
      continue;
    }
    any_active = true;
    // The smallest block has cells / blocks cells (integer division, decomposition.hpp).
    if (spec.cells[d] / dec.blocks[d] < 2)
      throw std::invalid_argument("HyprePoisson: " + std::to_string(dec.blocks[d]) + " blocks along " + dir +
                                  " is too fine a split for " + std::to_string(spec.cells[d]) +
                                  " cells: every block needs at least 2 cells (at most " +
                                  std::to_string(spec.cells[d] / 2) + " blocks)");
    const bool periodic = spec.lo[d] == PoissonBC::periodic;
    if (periodic != dec.periodic[d])
      throw std::invalid_argument(std::string("HyprePoisson: along ") + dir + " the Poisson spec is " +
                                  (periodic ? "periodic" : "not periodic") + " but the decomposition " +
                                  (dec.periodic[d] ? "periodic" : "not periodic") + "; they must agree");
  }
  if (!any_active)
    throw std::invalid_argument("HyprePoisson: the grid has a single cell; at least one direction needs two or more");
}

// SMG, given a periodic direction whose cell count is not a power of two or three times one,
// returns wrong corrections without an error (measured with hypre 2.26: periods 3, 5, 7, 9, 10,
// 14, 18, 20, 28 stall or stop at a residual of ~0.5; 2, 4, 6, 12, 16, 24, 48, 384 converge).
bool smg_takes_period(index_t p) {
  index_t odd = p;
  while (odd % 2 == 0) odd /= 2;
  return odd == 1 || (odd == 3 && p >= 6);
}

// The preconditioner of a singular problem with the constants projected out of its output.
// Without it SMG's corrections carry a constant that CG accumulates in x, and the digits lost
// under that constant left true residuals of 1e-9 where the recursive one said 1e-10 (16 x 16,
// Neumann x periodic). hypre's PCG passes this object back as the "solver" it was given.
struct Projection {
  HYPRE_StructSolver inner = nullptr;
  bool smg = false;
  HYPRE_StructVector ones = nullptr;
  double inverse_count = 0.0;  // 1 / cells of the whole grid
};

HYPRE_Int projected_setup(HYPRE_StructSolver self, HYPRE_StructMatrix A, HYPRE_StructVector b, HYPRE_StructVector x) {
  const auto* p = reinterpret_cast<const Projection*>(self);
  return p->smg ? HYPRE_StructSMGSetup(p->inner, A, b, x) : HYPRE_StructPFMGSetup(p->inner, A, b, x);
}

HYPRE_Int projected_solve(HYPRE_StructSolver self, HYPRE_StructMatrix A, HYPRE_StructVector b, HYPRE_StructVector x) {
  const auto* p = reinterpret_cast<const Projection*>(self);
  const HYPRE_Int code = p->smg ? HYPRE_StructSMGSolve(p->inner, A, b, x) : HYPRE_StructPFMGSolve(p->inner, A, b, x);
  const double sum = hypre_StructInnerProd(x, p->ones);  // global: hypre reduces over comm
  hypre_StructAxpy(-sum * p->inverse_count, p->ones, x);
  return code;
}

}  // namespace

HyprePreconditioner hypre_preconditioner_from(const std::string& name) {
  if (name == "pfmg") return HyprePreconditioner::pfmg;
  if (name == "smg") return HyprePreconditioner::smg;
  throw std::invalid_argument("hypre preconditioner '" + name + "' is not one of pfmg, smg");
}

struct HyprePoisson::Handles {
  HYPRE_StructGrid grid = nullptr;
  HYPRE_StructStencil stencil = nullptr;
  HYPRE_StructMatrix A = nullptr;
  HYPRE_StructVector b = nullptr, x = nullptr, r = nullptr;
  HYPRE_StructSolver pcg = nullptr, precond = nullptr;
  HYPRE_StructVector ones = nullptr;  // singular problems: the null space, for the projection
  Projection projection;
};

HyprePoisson::HyprePoisson(const PoissonSpec& global_spec, const Decomposition& decomposition, int rank,
                           MPI_Comm comm, HyprePreconditioner preconditioner)
    : preconditioner_(preconditioner),
      comm_(comm),
      halo_((validate(global_spec, decomposition, rank, comm), decomposition), rank, comm),
      h_(std::make_unique<Handles>()) {
  spec_ = global_spec;
  if (preconditioner_ == HyprePreconditioner::smg)
    for (int d = 0; d < 3; ++d)
      if (spec_.cells[d] > 1 && spec_.lo[d] == PoissonBC::periodic && !smg_takes_period(spec_.cells[d]))
        throw std::invalid_argument(std::string("HyprePoisson: smg cannot take the periodic ") + direction_name(d) +
                                    " direction of " + std::to_string(spec_.cells[d]) +
                                    " cells (hypre's SMG needs a power of two or three times one, >= 6, "
                                    "along a periodic direction); use pfmg");
  // HYPRE_Init sets up hypre's global state (memory, execution policy); once per process.
  static std::once_flag init;
  std::call_once(init, [] { HYPRE_Init(); });

  // hypre's axis 0 varies fastest in its box data, our last direction in storage: reversing the
  // active directions makes a ghosted block exactly hypre's value box (no packing).
  const auto c = decomposition.coordinates(rank);
  for (int d = 2; d >= 0; --d)
    if (spec_.cells[d] > 1) axis_[dims_++] = d;
  std::array<HYPRE_Int, 3> period{0, 0, 0};
  for (int a = 0; a < dims_; ++a) {
    const int d = axis_[a];
    lower_[a] = static_cast<int>(decomposition.first_cell(d, c[d]));
    upper_[a] = static_cast<int>(decomposition.end_cell(d, c[d])) - 1;
    value_lower_[a] = lower_[a] - static_cast<int>(layout().g[d]);
    value_upper_[a] = upper_[a] + static_cast<int>(layout().g[d]);
    if (spec_.lo[d] == PoissonBC::periodic) period[a] = static_cast<HYPRE_Int>(spec_.cells[d]);
  }

  check(HYPRE_StructGridCreate(comm_, dims_, &h_->grid), "GridCreate");
  check(HYPRE_StructGridSetExtents(h_->grid, lower_.data(), upper_.data()), "GridSetExtents");
  check(HYPRE_StructGridSetPeriodic(h_->grid, period.data()), "GridSetPeriodic");
  check(HYPRE_StructGridAssemble(h_->grid), "GridAssemble");

  // entry 0: the cell; 2a + 1 and 2a + 2: its low and high neighbours along hypre axis a
  check(HYPRE_StructStencilCreate(dims_, 2 * dims_ + 1, &h_->stencil), "StencilCreate");
  std::array<HYPRE_Int, 3> offset{0, 0, 0};
  check(HYPRE_StructStencilSetElement(h_->stencil, 0, offset.data()), "StencilSetElement");
  for (int a = 0; a < dims_; ++a) {
    offset = {0, 0, 0};
    offset[a] = -1;
    check(HYPRE_StructStencilSetElement(h_->stencil, 2 * a + 1, offset.data()), "StencilSetElement");
    offset[a] = 1;
    check(HYPRE_StructStencilSetElement(h_->stencil, 2 * a + 2, offset.data()), "StencilSetElement");
  }
  build_matrix();

  for (HYPRE_StructVector* v : {&h_->b, &h_->x, &h_->r}) {
    check(HYPRE_StructVectorCreate(comm_, h_->grid, v), "VectorCreate");
    check(HYPRE_StructVectorInitialize(*v), "VectorInitialize");
    check(HYPRE_StructVectorAssemble(*v), "VectorAssemble");
  }
  b_.assign(static_cast<std::size_t>(layout().size), 0.0);
  r_.assign(static_cast<std::size_t>(layout().size), 0.0);

  check(HYPRE_StructPCGCreate(comm_, &h_->pcg), "PCGCreate");
  // the 2-norm of the residual, as MultigridCG measures it (hypre's default is the
  // preconditioned norm <r, M r>)
  check(HYPRE_StructPCGSetTwoNorm(h_->pcg, 1), "PCGSetTwoNorm");
  check(HYPRE_StructPCGSetRelChange(h_->pcg, 0), "PCGSetRelChange");
  if (preconditioner_ == HyprePreconditioner::pfmg) {
    check(HYPRE_StructPFMGCreate(comm_, &h_->precond), "PFMGCreate");
    // one V-cycle from zero per CG iteration, one weighted-Jacobi sweep each way: a symmetric
    // cycle, as CG requires
    check(HYPRE_StructPFMGSetMaxIter(h_->precond, 1), "PFMGSetMaxIter");
    check(HYPRE_StructPFMGSetTol(h_->precond, 0.0), "PFMGSetTol");
    check(HYPRE_StructPFMGSetZeroGuess(h_->precond), "PFMGSetZeroGuess");
    check(HYPRE_StructPFMGSetRelaxType(h_->precond, 1), "PFMGSetRelaxType");
    check(HYPRE_StructPFMGSetNumPreRelax(h_->precond, 1), "PFMGSetNumPreRelax");
    check(HYPRE_StructPFMGSetNumPostRelax(h_->precond, 1), "PFMGSetNumPostRelax");
  } else {
    check(HYPRE_StructSMGCreate(comm_, &h_->precond), "SMGCreate");
    check(HYPRE_StructSMGSetMaxIter(h_->precond, 1), "SMGSetMaxIter");
    check(HYPRE_StructSMGSetTol(h_->precond, 0.0), "SMGSetTol");
    check(HYPRE_StructSMGSetZeroGuess(h_->precond), "SMGSetZeroGuess");
    check(HYPRE_StructSMGSetNumPreRelax(h_->precond, 1), "SMGSetNumPreRelax");
    check(HYPRE_StructSMGSetNumPostRelax(h_->precond, 1), "SMGSetNumPostRelax");
  }
  const bool smg = preconditioner_ == HyprePreconditioner::smg;
  if (spec_.singular()) {
    check(HYPRE_StructVectorCreate(comm_, h_->grid, &h_->ones), "VectorCreate");
    check(HYPRE_StructVectorInitialize(h_->ones), "VectorInitialize");
    check(HYPRE_StructVectorSetConstantValues(h_->ones, 1.0), "VectorSetConstantValues");
    check(HYPRE_StructVectorAssemble(h_->ones), "VectorAssemble");
    h_->projection = {h_->precond, smg, h_->ones,
                      1.0 / static_cast<double>(spec_.cells[0] * spec_.cells[1] * spec_.cells[2])};
    check(HYPRE_StructPCGSetPrecond(h_->pcg, projected_solve, projected_setup,
                                    reinterpret_cast<HYPRE_StructSolver>(&h_->projection)),
          "PCGSetPrecond");
  } else if (smg) {
    check(HYPRE_StructPCGSetPrecond(h_->pcg, HYPRE_StructSMGSolve, HYPRE_StructSMGSetup, h_->precond), "PCGSetPrecond");
  } else {
    check(HYPRE_StructPCGSetPrecond(h_->pcg, HYPRE_StructPFMGSolve, HYPRE_StructPFMGSetup, h_->precond), "PCGSetPrecond");
  }
  // The operator never changes: the multigrid hierarchy is built once, here.
  check(HYPRE_StructPCGSetup(h_->pcg, h_->A, h_->b, h_->x), "PCGSetup");
}

HyprePoisson::~HyprePoisson() {
  if (h_->pcg) HYPRE_StructPCGDestroy(h_->pcg);
  if (h_->precond) {
    if (preconditioner_ == HyprePreconditioner::pfmg)
      HYPRE_StructPFMGDestroy(h_->precond);
    else
      HYPRE_StructSMGDestroy(h_->precond);
  }
  for (HYPRE_StructVector v : {h_->b, h_->x, h_->r, h_->ones})
    if (v) HYPRE_StructVectorDestroy(v);
  if (h_->A) HYPRE_StructMatrixDestroy(h_->A);
  if (h_->stencil) HYPRE_StructStencilDestroy(h_->stencil);
  if (h_->grid) HYPRE_StructGridDestroy(h_->grid);
}

std::string HyprePoisson::name() const {
  return preconditioner_ == HyprePreconditioner::pfmg ? "hypre-pcg-pfmg" : "hypre-pcg-smg";
}

// A = -lap on this rank's cells. Couplings across a wall are zero (hypre ignores no entry, it
// needs them stated); Neumann then leaves the diagonal without that side, Dirichlet doubles it
// (the mirrored ghost -x_c contributes w x_c). Across periodic seams and rank seams the coupling
// is -w like any interior neighbour: hypre routes it.
void HyprePoisson::build_matrix() {
  check(HYPRE_StructMatrixCreate(comm_, h_->grid, h_->stencil, &h_->A), "MatrixCreate");
  check(HYPRE_StructMatrixInitialize(h_->A), "MatrixInitialize");
  const int entries = 2 * dims_ + 1;
  std::array<index_t, 3> n{1, 1, 1};
  index_t count = 1;
  for (int a = 0; a < dims_; ++a) {
    n[a] = upper_[a] - lower_[a] + 1;
    count *= n[a];
  }
  std::vector<double> values(static_cast<std::size_t>(count * entries), 0.0);
  for (index_t cell = 0; cell < count; ++cell) {
    double* v = &values[static_cast<std::size_t>(cell * entries)];
    index_t rest = cell;  // hypre's box order: axis 0 fastest
    for (int a = 0; a < dims_; ++a) {
      const index_t at = lower_[a] + rest % n[a];
      rest /= n[a];
      const int d = axis_[a];
      const double w = 1.0 / (spec_.spacing[d] * spec_.spacing[d]);
      const bool periodic = spec_.lo[d] == PoissonBC::periodic;
      auto side = [&](bool inside, PoissonBC bc, double& coupling) {
        if (inside || periodic) {
          coupling = -w;
          v[0] += w;
        } else if (bc == PoissonBC::dirichlet) {
          v[0] += 2.0 * w;
        }
      };
      side(at > 0, spec_.lo[d], v[2 * a + 1]);
      side(at < spec_.cells[d] - 1, spec_.hi[d], v[2 * a + 2]);
    }
  }
  std::vector<HYPRE_Int> which(static_cast<std::size_t>(entries));
  for (int e = 0; e < entries; ++e) which[static_cast<std::size_t>(e)] = e;
  check(HYPRE_StructMatrixSetBoxValues(h_->A, lower_.data(), upper_.data(), entries, which.data(), values.data()),
        "MatrixSetBoxValues");
  check(HYPRE_StructMatrixAssemble(h_->A), "MatrixAssemble");
}

void HyprePoisson::to_hypre(void* vector, const double* block) const {
  auto* lo = const_cast<int*>(lower_.data());
  auto* hi = const_cast<int*>(upper_.data());
  auto* vlo = const_cast<int*>(value_lower_.data());
  auto* vhi = const_cast<int*>(value_upper_.data());
  // hypre only reads `values` here; its interface is not const-correct
  check(HYPRE_StructVectorSetBoxValues2(static_cast<HYPRE_StructVector>(vector), lo, hi, vlo, vhi,
                                        const_cast<double*>(block)),
        "VectorSetBoxValues2");
}

void HyprePoisson::from_hypre(void* vector, double* block) const {
  auto* lo = const_cast<int*>(lower_.data());
  auto* hi = const_cast<int*>(upper_.data());
  auto* vlo = const_cast<int*>(value_lower_.data());
  auto* vhi = const_cast<int*>(value_upper_.data());
  check(HYPRE_StructVectorGetBoxValues2(static_cast<HYPRE_StructVector>(vector), lo, hi, vlo, vhi, block),
        "VectorGetBoxValues2");
}

double HyprePoisson::global_sum(double local) const {
  double total = 0.0;
  {
    const CommunicationTimer timer;
    MPI_Allreduce(&local, &total, 1, MPI_DOUBLE, MPI_SUM, comm_);
  }
  return total;
}

SolveReport HyprePoisson::solve(const double* rhs, double* x) {
  const Layout L = layout();
  const bool singular = spec_.singular();
  const double cells = static_cast<double>(spec_.cells[0] * spec_.cells[1] * spec_.cells[2]);
  double* b = b_.data();
  double* r = r_.data();
  // b = -rhs, less its global mean when constants are in the null space (the solvable part)
  const double mean = singular ? global_sum(interior_sum_q(L, [=](index_t q) { return rhs[q]; })) / cells : 0.0;
  for_each_interior(L, [=](index_t q) { b[q] = mean - rhs[q]; });
  SolveReport rep;
  rep.rhs_norm = std::sqrt(global_sum(interior_dot(L, b, b)));
  if (rep.rhs_norm == 0.0) {
    for_each_interior(L, [=](index_t q) { x[q] = 0.0; });
    halo_.fill(x);
    return rep;
  }
  to_hypre(h_->b, b);
  to_hypre(h_->x, x);
  check(HYPRE_StructPCGSetTol(h_->pcg, tolerance), "PCGSetTol");
  check(HYPRE_StructPCGSetAbsoluteTol(h_->pcg, absolute_tolerance), "PCGSetAbsoluteTol");
  check(HYPRE_StructPCGSetMaxIter(h_->pcg, max_iterations), "PCGSetMaxIter");
  // Not converging within max_iterations is reported, not thrown: the report says how far it
  // got, as MultigridCG's does.
  if (HYPRE_StructPCGSolve(h_->pcg, h_->A, h_->b, h_->x) != 0) HYPRE_ClearAllErrors();
  HYPRE_Int iterations = 0;
  check(HYPRE_StructPCGGetNumIterations(h_->pcg, &iterations), "PCGGetNumIterations");
  rep.iterations = iterations;
  from_hypre(h_->x, x);
  if (singular) {
    const double x_mean = global_sum(interior_sum_q(L, [=](index_t q) { return x[q]; })) / cells;
    for_each_interior(L, [=](index_t q) { x[q] -= x_mean; });
    to_hypre(h_->x, x);
  }
  // The true residual b - A x of the returned x (CG's recursive one drifts from it), r as scratch.
  to_hypre(h_->r, b);
  check(HYPRE_StructMatrixMatvec(-1.0, h_->A, h_->x, 1.0, h_->r), "MatrixMatvec");
  from_hypre(h_->r, r);
  rep.relative_residual = std::sqrt(global_sum(interior_dot(L, r, r))) / rep.rhs_norm;
  halo_.fill(x);
  return rep;
}

}  // namespace fluidbed
#endif
