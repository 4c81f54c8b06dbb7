"""The minimum fluidization velocity of the paper (§4, Eq. 22)."""

from __future__ import annotations

import math

#: Porosity at minimum fluidization assumed by the paper (simple-cubic packing, §4).
LOOSE_PACKING_POROSITY = 1.0 - math.pi / 6.0


def minimum_fluidization_velocity(
    diameter: float,
    particle_density: float,
    gas_density: float,
    gas_viscosity: float,
    gravity: float = 9.81,
    porosity: float = LOOSE_PACKING_POROSITY,
) -> float:
    """U_mf of Eq. 22: d_p^2 (rho_p - rho_f) g / (150 mu) * eps^3 / (1 - eps)  [m/s]."""
    return (
        diameter**2
        * (particle_density - gas_density)
        * gravity
        / (150.0 * gas_viscosity)
        * porosity**3
        / (1.0 - porosity)
    )
