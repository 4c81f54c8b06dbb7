"""How many ranks a launcher started, read from the environment it sets (without starting MPI),
so that a run started under `mpirun -np N` is never run N times over into the same folder."""

from __future__ import annotations

import os

from ..case.errors import CaseError

# Open MPI's mpirun, then the PMI of MPICH's hydra and of Slurm's srun.
RANK_COUNT_VARIABLES = ("OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE")


def launched_ranks() -> int:
    for name in RANK_COUNT_VARIABLES:
        value = os.environ.get(name, "")
        if value.isdigit():
            return int(value)
    return 1


def refuse_several_ranks() -> None:
    """A run is one process with threads (numerics.threads) until the decomposition across
    processes runs: N processes would each run the whole case into the same run directory."""
    ranks = launched_ranks()
    if ranks > 1:
        raise CaseError("mpirun -np", ranks, "a run takes one process (with numerics.threads threads) in this "
                        "version: start it without mpirun")
