"""fluidbed: Euler-Lagrange (CFD-DEM) simulation of gas-solid fluidized beds.

Axis convention: index 0 (x) is vertical and streamwise (gravity along -x); 1 and 2 lateral.
"""

__version__ = "0.1.0"

import os as _os

# numpy's BLAS pool would keep threads of its own spinning after each small matrix call and take
# cores from the compute core's OpenMP loops (30-40 % of the 2-core DEM throughput,
# benchmarks/README.md); a user's own setting wins. OpenMP's own wait policy is left alone here:
# `fluidbed run` and `fluidbed bench` choose it where it was measured to help (cli.py).
for _var in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    _os.environ.setdefault(_var, "1")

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
