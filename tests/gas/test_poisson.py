"""Pressure solvers against manufactured solutions, each other, and grid-independent MG cost."""
import numpy as np
import pytest

from fluidbed.gas import PoissonSolver

# 1-D factors satisfying each pair of boundary conditions on [0, 1] (value, wavenumber):
# periodic, Neumann-Neumann, Dirichlet-Dirichlet, Neumann-Dirichlet, Dirichlet-Neumann.
FACTORS = {
    ("periodic", "periodic"): (lambda x: np.sin(2 * np.pi * x), 2 * np.pi),
    ("neumann", "neumann"): (lambda x: np.cos(np.pi * x), np.pi),
    ("dirichlet", "dirichlet"): (lambda x: np.sin(np.pi * x), np.pi),
    ("neumann", "dirichlet"): (lambda x: np.cos(0.5 * np.pi * x), 0.5 * np.pi),
    ("dirichlet", "neumann"): (lambda x: np.sin(0.5 * np.pi * x), 0.5 * np.pi),
}


def manufactured(cells, bcs):
    """Exact phi = prod f_d(x_d) and lap(phi) = -sum k_d^2 phi at the cell centres."""
    coords = [(np.arange(n) + 0.5) / n for n in cells]
    grids = np.meshgrid(*coords, indexing="ij")
    phi = np.ones(cells)
    k2 = 0.0
    for d, bc in enumerate(bcs):
        if cells[d] == 1:
            continue
        f, k = FACTORS[bc]
        phi = phi * f(grids[d])
        k2 += k * k
    return phi, -k2 * phi


def solve_error(cells, bcs, method):
    lo = [b[0] for b in bcs]
    hi = [b[1] for b in bcs]
    length = [1.0, 1.0, 1.0 if cells[2] > 1 else 1.0 / cells[0]]
    solver = PoissonSolver(list(cells), length, lo, hi, method)
    phi, rhs = manufactured(cells, bcs)
    x = solver.solve(rhs)
    assert solver.report["relative_residual"] <= 1e-10
    singular = all(b[0] != "dirichlet" and b[1] != "dirichlet" for d, b in enumerate(bcs) if cells[d] > 1)
    if singular:
        phi = phi - phi.mean()
    return np.abs(x - phi).max(), solver.report["iterations"]


P, N, D = "periodic", "neumann", "dirichlet"
CASES_2D = [
    ((N, N), (P, P)),
    ((D, D), (P, P)),
    ((N, D), (P, P)),
    ((D, N), (P, P)),
    ((P, P), (P, P)),
    ((N, N), (N, N)),
    ((D, D), (N, D)),
]
CASES_3D = [
    ((N, N), (P, P), (P, P)),
    ((D, N), (P, P), (P, P)),
    ((N, N), (N, N), (N, N)),
    ((P, P), (D, D), (P, P)),
]


def methods_for(bcs, cells):
    lateral_periodic = all(bcs[d][0] == P for d in (1, 2) if cells[d] > 1)
    return ["multigrid", "fft"] if lateral_periodic and bcs[0][0] != P else ["multigrid"]


def convergence(sizes, make_cells, bcs):
    results = {}
    for method in methods_for(bcs, make_cells(sizes[0])):
        errors = [solve_error(make_cells(n), bcs, method)[0] for n in sizes]
        orders = [np.log2(errors[i] / errors[i + 1]) for i in range(len(errors) - 1)]
        results[method] = (errors, orders)
    return results


@pytest.mark.parametrize("bcs", CASES_2D, ids=lambda b: "-".join("".join(s[0] for s in p) for p in b))
def test_manufactured_2d_second_order(bcs):
    bcs = tuple(bcs) + ((P, P),)
    for method, (errors, orders) in convergence([16, 32, 64], lambda n: (n, n, 1), bcs).items():
        assert min(orders) > 1.9, (method, errors, orders)
        assert errors[-1] < 2e-3, (method, errors)


@pytest.mark.parametrize("bcs", CASES_3D, ids=lambda b: "-".join("".join(s[0] for s in p) for p in b))
def test_manufactured_3d_second_order(bcs):
    for method, (errors, orders) in convergence([12, 24, 48], lambda n: (n, n, n), bcs).items():
        assert min(orders) > 1.9, (method, errors, orders)


def test_multigrid_iterations_independent_of_grid():
    bcs = ((N, N), (P, P), (P, P))
    counts_2d = [solve_error((n, n, 1), bcs, "multigrid")[1] for n in (64, 128, 256)]
    counts_3d = [solve_error((n, n, n), bcs, "multigrid")[1] for n in (16, 32, 64)]
    walls = ((N, N), (N, N), (N, N))
    counts_walls = [solve_error((n, n, 1), walls, "multigrid")[1] for n in (64, 128, 256)]
    for counts in (counts_2d, counts_3d, counts_walls):
        assert max(counts) - min(counts) <= 3, (counts_2d, counts_3d, counts_walls)
        assert max(counts) <= 20


@pytest.mark.parametrize("cells", [(64, 48, 1), (24, 16, 12)])
@pytest.mark.parametrize("x_bc", [(N, N), (D, N), (D, D)])
def test_fft_and_multigrid_agree(cells, x_bc):
    rng = np.random.default_rng(3)
    rhs = rng.standard_normal(cells)
    length = [1.0, cells[1] / cells[0], cells[2] / cells[0]]
    lo, hi = [x_bc[0], P, P], [x_bc[1], P, P]
    a = PoissonSolver(list(cells), length, lo, hi, "multigrid")
    b = PoissonSolver(list(cells), length, lo, hi, "fft")
    xa, xb = a.solve(rhs), b.solve(rhs)
    assert a.report["relative_residual"] <= 1e-10
    assert b.report["relative_residual"] <= 1e-12
    assert b.report["iterations"] == 1
    assert np.abs(xa - xb).max() <= 1e-8 * np.abs(xb).max()
