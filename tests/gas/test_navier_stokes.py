"""Gas solver against analytic flows: Taylor-Green decay, Poiseuille, inflow to outflow."""
import numpy as np
import pytest

from fluidbed.gas import GasSolver

PERIODIC = ("periodic", "periodic", "periodic")


def taylor_green(n, dt, t_end, nu=0.1, sub_iterations=2, implicit_viscous=True):
    """2-D Taylor-Green vortex on [0, 2 pi]^2: u = sin x cos y F, v = -cos x sin y F, F = e^{-2 nu t}."""
    L = 2 * np.pi
    gas = GasSolver((n, n, 1), (L, L, L / n), boundary_lo=PERIODIC, boundary_hi=PERIODIC,
                    density=1.0, viscosity=nu, gravity=(0, 0, 0), sub_iterations=sub_iterations,
                    pressure_solver="multigrid", implicit_viscous=implicit_viscous)
    xf, xc = gas.face_positions(0), gas.cell_centres(1)
    yf, yc = gas.face_positions(1), gas.cell_centres(0)
    U, V = gas.superficial_velocity[0], gas.superficial_velocity[1]
    U[:, :, 0] = np.sin(xf)[:, None] * np.cos(xc)[None, :]
    V[:, :, 0] = -np.cos(yc)[:, None] * np.sin(yf)[None, :]
    gas.refresh()
    gas.advance(dt, int(round(t_end / dt)))
    F = np.exp(-2 * nu * gas.time)
    exact_u = np.sin(xf)[:, None] * np.cos(xc)[None, :] * F
    exact_v = -np.cos(yc)[:, None] * np.sin(yf)[None, :] * F
    err = max(np.abs(U[:, :, 0] - exact_u).max(), np.abs(V[:, :, 0] - exact_v).max())
    return err, U[:, :, 0].copy(), gas


def test_taylor_green_second_order_in_space():
    errors = [taylor_green(n, 0.01 * 32 / n, 0.5)[0] for n in (16, 32, 64)]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert orders.min() > 1.9, (errors, orders)


@pytest.mark.parametrize("implicit", [True, False], ids=["semi-implicit", "explicit"])
def test_taylor_green_second_order_in_time(implicit):
    # same grid, so the spatial error cancels against a fine-step reference
    _, reference, _ = taylor_green(32, 0.05 / 16, 0.5, implicit_viscous=implicit)
    errors = [np.abs(taylor_green(32, dt, 0.5, implicit_viscous=implicit)[1] - reference).max()
              for dt in (0.05, 0.025, 0.0125)]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert orders.min() > 1.8, (errors, orders)


def test_semi_implicit_viscous_step_beyond_explicit_limit():
    """nu dt / h^2 = 2, ten times the explicit limit: the factorised viscous operator keeps the
    Taylor-Green decay accurate."""
    n, nu = 32, 1.0
    h = 2 * np.pi / n
    err, _, _ = taylor_green(n, 2.0 * h * h / nu, 0.8, nu=nu)
    amplitude = np.exp(-2 * nu * 0.8)
    assert err < 5e-3 * amplitude


def test_taylor_green_keeps_discrete_divergence_zero():
    """Every sub-iteration ends with a projection (docs/gas.md): each of the last step's two
    pressure solves reaches the relative tolerance 1e-10, and the divergence of the face
    velocities, computed here from the faces, is zero to round-off: below 1e-13 U_max / h
    (measured 1e-15; a pressure tolerance of 1e-6 leaves 2e-11)."""
    n = 32
    _, _, gas = taylor_green(n, 0.02, 0.2)
    reports = gas.last_pressure_reports
    assert len(reports) == 2  # sub_iterations
    assert all(r["relative_residual"] <= 1e-10 and r["rhs_norm"] > 0 for r in reports), reports
    h = 2 * np.pi / n
    U, V = gas.superficial_velocity[0][:, :, 0], gas.superficial_velocity[1][:, :, 0]
    # periodic: face i is the lower face of cell i, and the upper face of the last cell is face 0
    divergence = (np.roll(U, -1, axis=0) - U) / h + (np.roll(V, -1, axis=1) - V) / h
    assert np.abs(divergence).max() < 1e-13 * np.abs(U).max() / h
    assert np.abs(gas.continuity_residual).max() < 1e-8


@pytest.mark.parametrize("n", [8, 16])
def test_poiseuille_between_no_slip_walls(n):
    """Steady channel flow driven by a body force G along x between walls at y = 0, H."""
    nu, H, G = 1.0, 1.0, 2.0
    gas = GasSolver((4, n, 1), (0.5, H, H / n), boundary_lo=("periodic", "noslip_wall", "periodic"),
                    boundary_hi=("periodic", "noslip_wall", "periodic"), density=1.0, viscosity=nu,
                    gravity=(G, 0, 0))
    assert gas.pressure_solver == "multigrid-cg"
    h = H / n
    y = gas.cell_centres(1)
    parabola = G / (2 * nu) * y * (H - y)
    gas.advance(0.2 * h * h / nu, int(1.6 * H * H / nu / (0.2 * h * h / nu)))
    u = gas.superficial_velocity[0][:, :, 0]
    # the discrete steady state is the parabola shifted by G h^2 / (8 nu) (ghost-cell wall)
    assert np.abs(u - (parabola + G * h * h / (8 * nu))[None, :]).max() < 1e-5 * parabola.max()
    assert np.abs(u - parabola[None, :]).max() <= 1.01 * G * h * h / (8 * nu)
    assert np.abs(gas.superficial_velocity[1]).max() < 1e-9 * parabola.max()


def test_slip_walls_keep_uniform_flow():
    gas = GasSolver((8, 8, 1), (1.0, 1.0, 0.125), boundary_lo=("periodic", "slip_wall", "periodic"),
                    boundary_hi=("periodic", "slip_wall", "periodic"), density=1.0, viscosity=0.05,
                    gravity=(0, 0, 0))
    gas.superficial_velocity[0][:] = 0.7
    gas.refresh()
    gas.advance(0.01, 20)
    assert np.abs(gas.superficial_velocity[0] - 0.7).max() < 1e-12
    assert np.abs(gas.superficial_velocity[1]).max() < 1e-12


@pytest.mark.parametrize("cells,solver", [((32, 8, 1), "fft"), ((32, 8, 1), "multigrid"),
                                          ((16, 8, 8), "fft"), ((16, 8, 8), "multigrid")])
def test_uniform_inflow_reaches_outflow(cells, solver):
    U_in = 0.4
    L = np.array([1.0, 0.25, 0.25 if cells[2] > 1 else 1.0 / 32])
    gas = GasSolver(cells, L, density=1.2, viscosity=1.8e-3, gravity=(-9.81, 0, 0),
                    inflow_velocity=U_in, pressure_solver=solver)
    rng = np.random.default_rng(1)
    gas.superficial_velocity[1][:] = 0.05 * rng.standard_normal(gas.superficial_velocity[1].shape)
    gas.refresh()
    column_area = L[1] * L[2]
    for _ in range(30):
        gas.step(2e-3)
        assert gas.inflow_rate == pytest.approx(U_in * column_area, rel=1e-14)
        assert abs(gas.outflow_rate - gas.inflow_rate) <= 1e-13 * gas.inflow_rate
    Ux = gas.superficial_velocity[0]
    # every cross-section carries the inflow: x-face flux averaged laterally equals U_in
    assert np.abs(Ux.mean(axis=(1, 2)) - U_in).max() < 1e-10 * U_in
    assert np.abs(gas.continuity_residual).max() < 1e-8 * U_in / gas.spacing[0]
    # hydrostatic balance: dp/dx = rho g away from the ends
    p = gas.pressure.mean(axis=(1, 2))
    dpdx = np.diff(p) / gas.spacing[0]
    assert np.abs(dpdx[2:-2] - 1.2 * -9.81).max() < 0.05 * 1.2 * 9.81


def test_stress_divergence_balances_hydrostatic_and_viscous_terms():
    """div(tau) balances the body force: steady Poiseuille, div(tau)_x = -rho G; hydrostatic
    column, div(tau)_x = -dp/dx = -rho g_x."""
    nu, H, G, rho = 1.0, 1.0, 2.0, 1.5
    gas = GasSolver((4, 16, 1), (0.5, H, H / 16), boundary_lo=("periodic", "noslip_wall", "periodic"),
                    boundary_hi=("periodic", "noslip_wall", "periodic"), density=rho,
                    viscosity=nu * rho, gravity=(G, 0, 0))
    h = H / 16
    gas.advance(0.2 * h * h / nu, int(1.6 / (0.2 * h * h)))
    div_tau = gas.stress_divergence()
    assert np.abs(div_tau[0] + rho * G).max() < 1e-5 * rho * G
    column = GasSolver((16, 4, 1), (1.0, 0.25, 1 / 16), density=rho, viscosity=1e-3,
                       gravity=(-9.81, 0, 0), inflow_velocity=0.1)
    column.advance(1e-3, 5)
    div_tau = column.stress_divergence()[0]
    assert np.abs(div_tau[1:-1] - rho * 9.81).max() < 1e-8 * rho * 9.81


@pytest.mark.parametrize("walls", ["noslip_wall", "slip_wall"])
def test_walled_duct_conserves_mass(walls):
    """3-D duct with walls in y and z (multigrid only): inflow reaches the outflow, the wall
    faces carry nothing, continuity holds to the solver tolerance."""
    U_in = 0.3
    gas = GasSolver((16, 8, 8), (1.0, 0.5, 0.5), boundary_lo=("inflow", walls, walls),
                    boundary_hi=("outflow", walls, walls), density=1.2, viscosity=1e-2,
                    gravity=(-9.81, 0, 0), inflow_velocity=U_in)
    assert gas.pressure_solver == "multigrid-cg"
    for _ in range(20):
        gas.step(5e-3)
        assert abs(gas.outflow_rate - gas.inflow_rate) <= 1e-13 * gas.inflow_rate
    V, W = gas.superficial_velocity[1], gas.superficial_velocity[2]
    assert V.shape == (16, 9, 8) and W.shape == (16, 8, 9)
    assert np.all(V[:, 0] == 0) and np.all(V[:, -1] == 0)
    assert np.all(W[:, :, 0] == 0) and np.all(W[:, :, -1] == 0)
    assert np.abs(gas.superficial_velocity[0].mean(axis=(1, 2)) - U_in).max() < 1e-10
    assert np.abs(gas.continuity_residual).max() < 1e-8 * U_in / gas.spacing[0]
    if walls == "noslip_wall":  # the boundary layers slow the gas near the walls
        U = gas.superficial_velocity[0]
        assert U[8, 4, 4] > U_in > U[8, 0, 4]


def test_bad_settings_name_the_key():
    with pytest.raises(ValueError, match="boundary_lo"):
        GasSolver((8, 8, 1), (1, 1, 0.125), boundary_lo=("inlet", "periodic", "periodic"))
    with pytest.raises(ValueError, match="pressure_solver"):
        GasSolver((8, 8, 1), (1, 1, 0.125), pressure_solver="sor")
    with pytest.raises(ValueError, match="fft"):
        GasSolver((8, 8, 1), (1, 1, 0.125), boundary_lo=("inflow", "slip_wall", "periodic"),
                  boundary_hi=("outflow", "slip_wall", "periodic"), pressure_solver="fft")
    with pytest.raises(ValueError, match="outflow"):
        GasSolver((8, 8, 1), (1, 1, 0.125), boundary_lo=("inflow", "periodic", "periodic"),
                  boundary_hi=("inflow", "periodic", "periodic"))
