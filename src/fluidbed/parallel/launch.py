"""How many ranks a launcher started, read from the environment it sets (without starting MPI),
so that a run started under `mpirun -np N` runs decomposed (ranks.py), never N times over into
the same folder."""

from __future__ import annotations

import os


# Open MPI's mpirun, then the PMI of MPICH's hydra and of Slurm's srun.
RANK_COUNT_VARIABLES = ("OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE")


def launched_ranks() -> int:
    for name in RANK_COUNT_VARIABLES:
        value = os.environ.get(name, "")
        if value.isdigit():
            return int(value)
    return 1


RANK_VARIABLES = ("OMPI_COMM_WORLD_RANK", "PMI_RANK", "PMIX_RANK")


def launched_rank() -> int:
    """This process's rank under a launcher (0 without one)."""
    for name in RANK_VARIABLES:
        value = os.environ.get(name, "")
        if value.isdigit():
            return int(value)
    return 0
