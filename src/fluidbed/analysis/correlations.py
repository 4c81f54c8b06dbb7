"""Classical fluidization correlations used by the paper (§4, §5.4) as reference values.

The minimum fluidization velocity (Eq. 22) lives in :mod:`fluidbed.physics.correlations`, below
both the case (which derives the inlet velocity from it) and the analyses; it is re-exported here.
"""

from __future__ import annotations

import math

import numpy as np

from ..physics.correlations import LOOSE_PACKING_POROSITY, minimum_fluidization_velocity

__all__ = ["LOOSE_PACKING_POROSITY", "bubble_rise_velocity", "bulk_residence_time", "cell_catchment_area",
           "darton_bubble_diameter", "equivalent_diameter", "minimum_fluidization_velocity"]


def bubble_rise_velocity(equivalent_diameter, gravity: float = 9.81):
    """U_B of Eq. 33: 0.71 sqrt(g D_e)  [m/s]; accepts arrays."""
    return 0.71 * np.sqrt(gravity * np.asarray(equivalent_diameter, dtype=float))


def cell_catchment_area(spacing, dimension: int) -> float:
    """Default catchment area A0 of Eq. 34: the area of one grid cell (§5.4.2).

    The inlet velocity is uniform, so every cell of the distributor plane acts as an orifice:
    in 3-D A0 = dy dz (a face of the inlet plane); in 2-D the paper's 'grid cell area' dx dy.
    For the paper's grid (dx = dy = dz = 0.15/384 m) 4 sqrt(A0) = 1.5625e-3 m (a length; the
    text says m^2).
    """
    spacing = np.asarray(spacing, dtype=float)
    return float(spacing[1] * spacing[2]) if dimension == 3 else float(spacing[0] * spacing[1])


def darton_bubble_diameter(
    height,
    inlet_velocity: float,
    minimum_fluidization_velocity: float,
    catchment_area: float,
    gravity: float = 9.81,
):
    """Mean bubble diameter at height h of Darton et al., Eq. 34  [m]; accepts arrays.

    D_b = 0.54 (U_in - U_mf)^0.4 (h + 4 sqrt(A0))^0.8 g^-0.2.
    """
    excess = max(inlet_velocity - minimum_fluidization_velocity, 0.0)
    h = np.asarray(height, dtype=float)
    return 0.54 * excess**0.4 * (h + 4.0 * math.sqrt(catchment_area)) ** 0.8 * gravity**-0.2


def bulk_residence_time(bed_height: float, inlet_velocity: float) -> float:
    """t_bulk = H / U_in (§5.3): the time a plug flow at the superficial velocity takes  [s]."""
    return bed_height / inlet_velocity


def equivalent_diameter(measure, dimension: int):
    """D_e (§5.4.2): diameter of the disk (2-D, measure = area) or sphere (3-D, volume)."""
    m = np.asarray(measure, dtype=float)
    if dimension == 2:
        return np.sqrt(4.0 * m / math.pi)
    return np.cbrt(6.0 * m / math.pi)
