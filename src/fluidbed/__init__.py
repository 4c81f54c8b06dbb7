"""fluidbed: Euler-Lagrange (CFD-DEM) simulation of gas-solid fluidized beds.

Axis convention: index 0 (x) is vertical and streamwise (gravity along -x); 1 and 2 lateral.
"""

__version__ = "0.1.0"

import os as _os

# The compute core threads with OpenMP; settings read when the core is first loaded (a user's
# own environment wins):
# - numpy's BLAS pool would keep threads of its own spinning after each small matrix call and
#   take cores from the core's loops;
# - OpenMP workers should wait by spinning for a few milliseconds between the several parallel
#   loops of a step rather than sleep after a fraction of one: on a virtual machine a sleeping
#   core wakes slowly.
# Each cost 30-40 % of the 2-core DEM throughput (benchmarks/README.md).
for _var, _value in (("OPENBLAS_NUM_THREADS", "1"), ("MKL_NUM_THREADS", "1"), ("GOMP_SPINCOUNT", "3000000")):
    _os.environ.setdefault(_var, _value)

from .case import Case, CaseError  # noqa: E402
from .errors import RunFailure  # noqa: E402


def __getattr__(name):
    # The simulation pulls in the compiled core; import it on first use so that the case and
    # analysis packages work without it.
    if name == "Simulation":
        from .simulation import Simulation

        return Simulation
    raise AttributeError(name)


__all__ = ["Case", "CaseError", "RunFailure", "Simulation", "__version__"]
