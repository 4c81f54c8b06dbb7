"""The ranks of a run started with `mpirun -np N`: the communicator, which rank this is, the
decomposition of the case's grid into one block per rank, and the few collective steps the
Python side takes (agreeing on a check made by rank 0, gathering particles for output)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _core
from ..case.errors import CaseError
from .launch import launched_ranks


@dataclass(frozen=True)
class Ranks:
    comm: object | None = None  # mpi4py's COMM_WORLD; None for one process
    rank: int = 0
    size: int = 1

    @property
    def several(self) -> bool:
        return self.size > 1

    @property
    def root(self) -> bool:
        return self.rank == 0

    @property
    def fortran_comm(self) -> int:
        return self.comm.py2f() if self.comm is not None else 0

    def on_root(self, work):
        """work() on rank 0, its result (or its exception) on every rank: a check that reads
        the disk is made once, and every rank stops together when it fails."""
        if not self.several:
            return work()
        outcome = None
        if self.root:
            try:
                outcome = (True, work())
            except (CaseError, OSError) as err:
                outcome = (False, err)
        ok, value = self.comm.bcast(outcome, root=0)
        if not ok:
            raise value
        return value

    def all_or_none(self, work):
        """work() on every rank; when it fails on any (CaseError, OSError, ValueError), the
        first rank's failure is raised on every rank, so that none waits on the others."""
        try:
            outcome = (True, work())
        except (CaseError, OSError, ValueError) as err:
            outcome = (False, err)
        if not self.several:
            if not outcome[0]:
                raise outcome[1]
            return outcome[1]
        failures = [err for ok, err in self.comm.allgather((outcome[0], None if outcome[0] else outcome[1])) if not ok]
        if failures:
            raise failures[0]
        return outcome[1]

    def gather_rows(self, arrays: dict, by: str = "id") -> dict | None:
        """Every rank's rows of these arrays on rank 0, ordered by the array `by` (None
        elsewhere)."""
        if not self.several:
            return arrays
        parts = self.comm.gather(arrays, root=0)
        if not self.root:
            return None
        joined = {k: np.concatenate([p[k] for p in parts]) for k in arrays}
        order = np.argsort(joined[by], kind="stable")
        return {k: v[order] for k, v in joined.items()}

    def total(self, value):
        return self.comm.allreduce(value) if self.several else value

    def maximum(self, value):
        if not self.several:
            return value
        from mpi4py import MPI

        return self.comm.allreduce(value, op=MPI.MAX)

    def any(self, flag: bool) -> bool:
        """Whether the flag is set on any rank (every rank gets the answer)."""
        if not self.several:
            return bool(flag)
        from mpi4py import MPI

        return bool(self.comm.allreduce(bool(flag), op=MPI.LOR))


#: How long a rank that stops on an error waits for the others to stop on it too.
AGREEMENT_SECONDS = 20.0
_agreement = None  # a copy of COMM_WORLD for agreeing on a stop, apart from the run's collectives


def all_stop_together(timeout: float = AGREEMENT_SECONDS) -> bool:
    """Whether every rank reached this call (each stopping on the same error) within the
    timeout, on a communicator of its own so that it cannot pair with the run's collectives.
    False means the error is this rank's alone, and the others wait in the run: the caller
    then aborts them. True on one process, and before any collective call was made (every
    rank then runs the same checks of the same input)."""
    if _agreement is None:
        return True
    import time

    request = _agreement.Ibarrier()
    deadline = time.monotonic() + timeout
    while not request.Test():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.01)
    return True


def world() -> Ranks:
    """The ranks this process belongs to; one process without a launcher."""
    n = launched_ranks()
    if n == 1:
        return Ranks()
    if not getattr(_core, "with_mpi", False):
        raise CaseError("mpirun -np", n, "needs fluidbed built with MPI: install Open MPI (Debian: apt-get install "
                        "openmpi-bin libopenmpi-dev), then rerun ./setup.sh")
    try:
        from mpi4py import MPI
    except ImportError:
        raise CaseError("mpirun -np", n, "needs mpi4py: pip install 'fluidbed[mpi]' (./setup.sh installs it "
                        "where Open MPI is found)") from None
    comm = MPI.COMM_WORLD
    global _agreement
    if _agreement is None:
        _agreement = comm.Dup()
    return Ranks(comm, comm.Get_rank(), comm.Get_size())


def decomposition_for(case, ranks: Ranks):
    """numerics.decomposition, or by default lateral cuts only (a bed is about uniform across,
    not up the vertical, so each block then holds a like share of the particles), with the
    fewest seam faces; the vertical is cut too only when the lateral directions cannot take
    the ranks."""
    given = case.numerics.decomposition
    if given is None:
        lateral = [1, *case.cells[1:]]  # a direction of one cell is never cut
        try:
            blocks = _core.choose_decomposition(lateral, case.periodic, ranks.size).blocks
            return _core.Decomposition(case.cells, blocks, case.periodic)
        except ValueError:
            pass
        try:
            return _core.choose_decomposition(case.cells, case.periodic, ranks.size)
        except ValueError as err:
            raise CaseError("mpirun -np", ranks.size, f"does not fit the grid {list(case.cells)}: {err}") from None
    blocks = list(given) + [1] * (3 - len(given))
    if int(np.prod(blocks)) != ranks.size:
        raise CaseError("numerics.decomposition", list(given), f"must multiply to the {ranks.size} ranks of the run")
    for d, (b, n) in enumerate(zip(blocks, case.cells)):
        if b > n // 2 and b > 1:
            raise CaseError("numerics.decomposition", list(given),
                            f"cuts direction {'xyz'[d]} into {b} blocks, more than its {n} cells allow (2 cells per block at least)")
    return _core.Decomposition(case.cells, blocks, case.periodic)


def check_supported(case, ranks: Ranks) -> None:
    """What several ranks cannot run yet (and what needs several), refused with the key to change."""
    if not ranks.several:
        if case.gas.enabled and case.gas.pressure_solver == "hypre":
            raise CaseError("gas.pressure_solver", "hypre", "solves across ranks: run under mpirun, or use 'auto'")
        return
    if case.gas.enabled and case.gas.pressure_solver == "multigrid":
        raise CaseError("gas.pressure_solver", case.gas.pressure_solver,
                        f"must be 'auto' or 'fft' on {ranks.size} ranks: 'multigrid' solves on one process; several "
                        "ranks take the FFT across ranks (lateral cuts of a lateral-periodic box) or hypre's "
                        "multigrid-preconditioned CG")
    if case.numerics.sort_interval != 1:
        raise CaseError("numerics.sort_interval", case.numerics.sort_interval,
                        "must be 1 on several ranks (each rank restores the common particle order at every list build)")


def near_block(case, decomposition, rank: int):
    """wanted(bounds) -> whether a box of particle centres ((2, 3): lowest and highest corner)
    may hold centres of the rank's block: its cells' extent, open beyond a wall (centres there
    belong to the block at the wall) and with the periodic images of the box. It may accept
    more than it needs; the rows read are then sorted by their owner."""
    extents = []
    for d, (first, end) in enumerate(decomposition.cell_range(rank)):
        spacing = case.box_length[d] / case.cells[d]
        lo, hi = first * spacing, end * spacing
        if not case.periodic[d]:
            lo = -np.inf if first == 0 else lo
            hi = np.inf if end == case.cells[d] else hi
        shifts = (-case.box_length[d], 0.0, case.box_length[d]) if case.periodic[d] else (0.0,)
        extents.append((lo, hi, shifts))

    def wanted(bounds) -> bool:
        low, high = np.asarray(bounds)
        return all(any(low[d] + s <= hi and high[d] + s >= lo for s in shifts)
                   for d, (lo, hi, shifts) in enumerate(extents))
    return wanted
