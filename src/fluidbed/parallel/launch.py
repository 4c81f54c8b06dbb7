"""How many ranks a launcher started and which one this is, read from the environment it sets
(without starting MPI), so that a run started under `mpirun -np N` runs decomposed (ranks.py),
never N times over into the same folder."""

from __future__ import annotations

import os

# Open MPI's mpirun, then the PMI of MPICH's hydra and of Slurm's srun.
RANK_COUNT_VARIABLES = ("OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE")
RANK_VARIABLES = ("OMPI_COMM_WORLD_RANK", "PMI_RANK", "PMIX_RANK")


def _launcher_number(names: tuple, without: int) -> int:
    for name in names:
        value = os.environ.get(name, "")
        if value.isdigit():
            return int(value)
    return without


def launched_ranks() -> int:
    """The ranks a launcher started (1 without one)."""
    return _launcher_number(RANK_COUNT_VARIABLES, 1)


def launched_rank() -> int:
    """This process's rank under a launcher (0 without one)."""
    return _launcher_number(RANK_VARIABLES, 0)
