"""fluidbed: Euler-Lagrange (CFD-DEM) simulation of gas-solid fluidized beds.

Axis convention: index 0 (x) is vertical and streamwise (gravity along -x); 1 and 2 lateral.
"""

__version__ = "0.1.0"

from .case import Case, CaseError  # noqa: E402


def __getattr__(name):
    # The simulation pulls in the compiled core; import it on first use so that the case and
    # analysis packages work without it.
    if name == "Simulation":
        from .simulation import Simulation

        return Simulation
    raise AttributeError(name)


__all__ = ["Case", "CaseError", "Simulation", "__version__"]
