"""The gas step's explicit convection and its sub-iterations: a fixed-point iteration of
Crank-Nicolson whose Jacobian holds no convection is, after K sub-iterations, Crank-Nicolson's
amplification (1 + z/2) / (1 - z/2) = 1 + z + z^2/2 + z^3/4 + ... cut after z^K, for an advected
Fourier mode z = i lambda (lambda = CFL sin(k dx) summed over directions). With K = 2 it is
Heun's scheme, |G|^2 = 1 + lambda^4 / 4: central convection grows
at any CFL unless viscosity damps it. With K = 3, |G|^2 = 1 - lambda^4 / 4 + lambda^6 / 16 <= 1
up to lambda = 2. A nearly inviscid uniform flow carrying noise shows both (docs/gas.md)."""
import numpy as np
import pytest

from fluidbed.gas import GasSolver

PERIODIC = ("periodic", "periodic", "periodic")


def noise_growth(cfl, sub_iterations, steps=400, n=32, viscous_number=0.002):
    """Energy of the noise after `steps`, over its start: a uniform flow (1, 0.7) m/s over a
    periodic unit square, with nu dt / dx^2 = viscous_number at CFL 0.3."""
    h = 1.0 / n
    nu = viscous_number * h / 0.3
    gas = GasSolver((n, n, 1), (1.0, 1.0, h), boundary_lo=PERIODIC, boundary_hi=PERIODIC,
                    density=1.0, viscosity=nu, gravity=(0, 0, 0), sub_iterations=sub_iterations,
                    pressure_solver="multigrid")
    rng = np.random.default_rng(0)
    U, V = gas.superficial_velocity[0], gas.superficial_velocity[1]
    U[...] = 1.0 + 1e-3 * rng.standard_normal(U.shape)
    V[...] = 0.7 + 1e-3 * rng.standard_normal(V.shape)
    gas.refresh()
    start = np.var(U) + np.var(V)
    with np.errstate(all="ignore"):
        gas.advance(cfl * h, steps)
        end = np.var(U) + np.var(V)
    return end / start if np.isfinite(end) else np.inf


@pytest.mark.parametrize("cfl", [0.5, 0.8])
def test_two_sub_iterations_let_noise_grow(cfl):
    assert noise_growth(cfl, 2) > 10.0


@pytest.mark.parametrize("cfl", [0.5, 0.8])
def test_three_sub_iterations_damp_it(cfl):
    assert noise_growth(cfl, 3) < 0.1
