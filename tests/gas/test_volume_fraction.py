"""Variable gas volume fraction: discrete continuity with a moving eps_f, uniform eps_f u_f."""
import numpy as np
import pytest

from fluidbed.gas import GasSolver


def blob(gas, t, centre0=0.3, speed=0.5, width=0.08, depth=0.35):
    x = gas.cell_centres(0)[:, None, None]
    y = gas.cell_centres(1)[None, :, None]
    r2 = (x - centre0 - speed * t) ** 2 + (y - 0.5 * gas.length[1]) ** 2
    return 1.0 - depth * np.exp(-r2 / width**2) + 0 * gas.cell_centres(2)[None, None, :]


@pytest.mark.parametrize("cells,solver", [((48, 24, 1), "fft"), ((48, 24, 1), "multigrid"),
                                          ((24, 12, 6), "fft")])
def test_moving_volume_fraction_satisfies_continuity(cells, solver):
    length = (1.0, 0.5, 0.5 * cells[2] / cells[1])
    U_in = 0.3
    gas = GasSolver(cells, length, density=1.2, viscosity=1.8e-4, gravity=(-9.81, 0, 0),
                    inflow_velocity=U_in, pressure_solver=solver)
    dt = 2e-3
    gas.volume_fraction[:] = blob(gas, 0.0)
    gas.volume_fraction_next[:] = gas.volume_fraction
    gas.refresh()
    worst = 0.0
    for n in range(40):
        eps_new = blob(gas, (n + 1) * dt)
        rate = np.abs(eps_new - gas.volume_fraction).max() / dt
        gas.volume_fraction_next[:] = eps_new
        gas.step(dt)
        worst = max(worst, np.abs(gas.continuity_residual).max() / rate)
        # globally: outflow = inflow - d/dt of the gas volume, to round-off
        assert abs(gas.outflow_rate - (gas.inflow_rate - gas.storage_rate)) <= 1e-12 * gas.inflow_rate
        assert np.array_equal(gas.volume_fraction, eps_new)
    assert worst < 1e-8, worst


def test_uniform_flow_through_fixed_layered_volume_fraction():
    """eps_f(x) varying with height: eps_f u_f stays exactly U_in, u_f = U_in / eps_f."""
    cells = (40, 8, 1)
    gas = GasSolver(cells, (1.0, 0.2, 0.025), density=1.2, viscosity=1.8e-3, gravity=(-9.81, 0, 0),
                    inflow_velocity=0.25)
    x = gas.cell_centres(0)
    gas.volume_fraction[:] = (0.7 + 0.25 * np.sin(2 * np.pi * x))[:, None, None]
    gas.volume_fraction_next[:] = gas.volume_fraction
    gas.refresh()
    gas.superficial_velocity[0][:] = 0.25
    gas.refresh()
    gas.advance(1e-3, 50)
    Ux = gas.superficial_velocity[0]
    assert np.abs(Ux - 0.25).max() < 1e-10
    assert np.abs(gas.superficial_velocity[1]).max() < 1e-10
    eps_face = np.empty(Ux.shape[0])
    e = gas.volume_fraction[:, 0, 0]
    eps_face[1:-1] = 0.5 * (e[1:] + e[:-1])
    eps_face[0], eps_face[-1] = e[0], e[-1]
    assert np.abs(gas.velocity[0][:, :, 0] - 0.25 / eps_face[:, None]).max() < 1e-10


def test_uniform_inflow_through_fixed_blob_keeps_mean_flux_uniform():
    """The paper's Fig. 8b check: with a fixed 2-D eps_f, every cross-section carries U_in."""
    gas = GasSolver((48, 24, 1), (1.0, 0.5, 1 / 48), density=1.2, viscosity=1.8e-4,
                    gravity=(-9.81, 0, 0), inflow_velocity=0.3)
    gas.volume_fraction[:] = blob(gas, 0.4)
    gas.volume_fraction_next[:] = gas.volume_fraction
    gas.refresh()
    gas.advance(2e-3, 40)
    flux = gas.superficial_velocity[0].mean(axis=(1, 2))
    assert np.abs(flux - 0.3).max() < 1e-10
    assert np.abs(gas.continuity_residual).max() < 1e-8 * 0.3 / gas.spacing[0]
