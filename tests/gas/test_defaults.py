"""The gas solver's own defaults are the case schema's (Table 1), so both give the same gas."""

import pytest

from fluidbed.case import SCHEMA
from fluidbed.gas import GasSolver


@pytest.mark.parametrize("name", ["density", "viscosity"])
def test_gas_solver_defaults_are_table_1(name):
    gas = GasSolver((8, 4, 1), (0.1, 0.05, 0.0125))
    assert getattr(gas, name) == SCHEMA["gas"][name].default
