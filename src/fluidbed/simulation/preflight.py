"""Will the run fit? The memory a case needs, estimated from what the core allocates, checked
against the machine before anything is allocated: an allocation that fails deep inside the core
ends in a std::bad_alloc traceback (or the kernel's out-of-memory killer) after the setup work.

The figures count every array the core and the Python layer hold at their peak, transient copies
included, so they are a modest over-estimate of a run's steady memory.
"""

from __future__ import annotations

import math
import os

from ..case import Case, CaseError

GIB = 2**30

# Per particle [B]. The DEM core (particle store, bins, neighbour list) was measured at 151-197 B
# in lattices with 2-3 half-list entries per particle (docs/particles.md); 220 leaves room for a
# settled bed's few more entries of 5 B. The paper's 3-D case measured 257 B with the gas samples
# below (34.6 M particles, and 15.8 GiB peak for the whole process, on a 23.5 GiB machine).
DEM_BYTES_PER_PARTICLE = 220
# With the gas: the fluid samples of ParticleStore (12 doubles) and CoupledStep's per-particle
# scratch (5 doubles).
GAS_BYTES_PER_PARTICLE = 8 * (12 + 5)
# Python's copies, the largest of which live at one time: a checkpoint's copy of the state
# (position, velocity, force, radius, inverse mass, id: 12 numbers); a snapshot's copy (8
# numbers) and the initial arrays handed to the core (11) are not held beside it.
PYTHON_BYTES_PER_PARTICLE = 8 * 12

# With friction (docs/particles.md, "Friction and rotation"): spins, their stage and torques (9
# doubles), the walls' springs (18), a byte of touched walls and the sweep's partner sums (6
# doubles); per half-list entry partner, image and touching byte (6 B), the spring (24) and the
# flat copy of partners that keys the springs (4, and a byte of margin); the midpoint rule
# keeps the stage of each spring besides (18 doubles and 24 B per entry), velocity Verlet none:
# measured 749 B per particle in all with the stages in the 3-D lattice of 3 entries per
# particle (benchmarks/README.md), allowed for 6 entries here as for a settled bed; and
# Python's checkpoint copies (spins, torques, wall springs: 24 numbers; a pair spring by ids:
# 5 numbers for each of about 3 contacts). 32 B more cover the history's row starts and what
# the items above leave out: the settled Verlet bed of tests/run/test_preflight.py measured
# 1,035 B per particle with rolling resistance, 28 B above their sum.
FRICTION_CORE_BYTES_PER_PARTICLE = 8 * 27 + 1 + 8 * 6 + 6 * (6 + 24 + 5) + 32
FRICTION_STAGE_BYTES_PER_PARTICLE = 8 * 18 + 6 * 24
FRICTION_BYTES_PER_PARTICLE = FRICTION_CORE_BYTES_PER_PARTICLE + 8 * (24 + 3 * 5)
# With rolling resistance besides: the walls' rolling springs (18 doubles), 3 more partner sums,
# per entry the rolling spring (24 B), their stages for the midpoint rule (18 doubles and 24 B
# per entry), Python's copies (18 + 3 x 3).
ROLLING_CORE_BYTES_PER_PARTICLE = 8 * 18 + 8 * 3 + 6 * 24
ROLLING_STAGE_BYTES_PER_PARTICLE = 8 * 18 + 6 * 24
ROLLING_BYTES_PER_PARTICLE = ROLLING_CORE_BYTES_PER_PARTICLE + 8 * (18 + 3 * 3)

# Per gas cell, ghost layers included [B], in doubles:
GAS_SOLVER_FIELDS = 36       # GasSolver: 4 scalar fields, 2 pressure work fields, 10 face vectors x 3
PRESSURE_SOLVER_FIELDS = 11  # multigrid-CG: 6 Krylov vectors, 3 per level (x, b, r), coarser levels <= 1/3 more
COUPLING_FIELDS = 11         # CoupledStep: 5 mollified quantities + eps; the mollifier's tile buffers: 5
PYTHON_FIELDS = 5            # copies of eps, p and u for a snapshot or a checkpoint (not both at once)
GAS_BYTES_PER_CELL = 8 * (GAS_SOLVER_FIELDS + PRESSURE_SOLVER_FIELDS + COUPLING_FIELDS + PYTHON_FIELDS)

# Neighbour-search bins (cpp/particles/cell_bins.hpp): one 32-bit offset each; a bin spans the
# list radius d_p + lambda + skin along x and y and half of it along z.
BYTES_PER_BIN = 4
BIN_FRACTION = (1, 1, 2)
# The core indexes particles and bins with 32-bit integers.
MAX_INDEX = 2**31 - 1


def ghosted_cells(cells) -> int:
    """Cells of one gas field with its ghost layer (none along a single-cell direction)."""
    return math.prod(n + 2 if n > 1 else n for n in cells)


def list_reach(case: Case) -> float:
    """The neighbour list's reach: the largest contact distance (two of the largest particles)
    plus the force range and the skin, as the particle solver sizes it."""
    p = case.particles
    return case.sizes.largest + p.force_range + case.numerics.neighbor_skin * p.diameter


def bin_count(case: Case) -> int:
    radius = list_reach(case)
    return math.prod(max(1, math.floor(L * k / radius)) for L, k in zip(case.box_length, BIN_FRACTION))


def estimate_bytes(case: Case, particle_count: int) -> dict[str, int]:
    """Bytes for the particles, the gas cells and the bins, keyed by the case key that sets each."""
    per_particle = DEM_BYTES_PER_PARTICLE + PYTHON_BYTES_PER_PARTICLE
    p = case.particles
    midpoint = case.time.integrator == "rk2"
    if p.friction > 0.0 or p.wall_friction > 0.0:
        per_particle += FRICTION_BYTES_PER_PARTICLE + (FRICTION_STAGE_BYTES_PER_PARTICLE if midpoint else 0)
        if p.rolling_friction > 0.0 or p.wall_rolling_friction > 0.0:
            per_particle += ROLLING_BYTES_PER_PARTICLE + (ROLLING_STAGE_BYTES_PER_PARTICLE if midpoint else 0)
    cells = 0
    if case.gas.enabled:
        per_particle += GAS_BYTES_PER_PARTICLE
        cells = ghosted_cells(case.cells) * GAS_BYTES_PER_CELL
    return {"particles": particle_count * per_particle, "domain.cells": cells,
            "domain.length": bin_count(case) * BYTES_PER_BIN}


def machine_memory() -> tuple[int, int]:
    """(available, installed) bytes: MemAvailable of /proc/meminfo where there is one."""
    installed = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024, installed
    except OSError:
        pass
    return installed, installed


def _value_of(case: Case, key: str, particle_count: int):
    return {"particles": particle_count, "domain.cells": case.cells[:case.dimension],
            "domain.length": case.box_length[:case.dimension]}[key]


# On several ranks without the split at hand, a block's share may exceed the even split by its
# ghosts and an uneven cut; with it (node_estimate's shares and decomposition) each rank's own
# particles, ghosts and block are counted instead.
RANK_SHARE_MARGIN = 1.25
# Cells beyond a rank seam that the mollifier deposits into before folding them back: its
# kernel's reach (support 2.5 dx, Eq. 17, plus the drift of a centre between list builds).
MOLLIFIER_MARGIN_CELLS = 4
# How many ranks of the run share this node, as the launcher tells it (Open MPI, MPICH, Slurm).
LOCAL_RANK_COUNT_VARIABLES = ("OMPI_COMM_WORLD_LOCAL_SIZE", "MPI_LOCALNRANKS", "SLURM_NTASKS_PER_NODE")


def ranks_on_this_node(ranks: int) -> int:
    for name in LOCAL_RANK_COUNT_VARIABLES:
        value = os.environ.get(name, "")
        if value.isdigit():
            return min(ranks, int(value))
    return ranks  # unknown: all of them, the cautious guess


def node_estimate(case: Case, particle_count: int, ranks: int, shares=None, decomposition=None) -> dict[str, int]:
    """What the ranks of this node need together; one process: the whole estimate. With each
    rank's particle count (shares) and the decomposition: the heaviest ranks, as many as share
    the node, each with its own particles and their ghosts, its block's cells with ghost
    layers and mollifier margins, and its bins. Without: even shares with RANK_SHARE_MARGIN."""
    if ranks == 1:
        return estimate_bytes(case, particle_count)
    local = ranks_on_this_node(ranks)
    if shares is None or decomposition is None:
        share = math.ceil(particle_count / ranks * RANK_SHARE_MARGIN)
        parts = estimate_bytes(case, share)
        whole = estimate_bytes(case, 0)  # the grid's cells and bins, shared out like the particles
        return {"particles": parts["particles"] * local,
                **{key: math.ceil(whole[key] * RANK_SHARE_MARGIN * local / ranks) for key in ("domain.cells", "domain.length")}}
    loads = [rank_estimate(case, shares[rank], decomposition, rank) for rank in range(ranks)]
    heaviest = sorted(loads, key=lambda load: sum(load.values()), reverse=True)[:local]
    return {key: sum(load[key] for load in heaviest) for key in loads[0]}


def rank_widening(case: Case, decomposition, rank: int) -> float:
    """The rank's block with its ghost window (the neighbour list's reach beyond each cut face),
    over the block: the rows its store holds per own particle."""
    reach = list_reach(case)
    widened = 1.0
    for d, (first, end) in enumerate(decomposition.cell_range(rank)):
        if decomposition.blocks[d] > 1:
            widened *= 1.0 + 2.0 * reach / ((end - first) * case.box_length[d] / case.cells[d])
    return widened


def rank_estimate(case: Case, own_particles: int, decomposition, rank: int) -> dict[str, int]:
    """One rank's bytes: its particles with the ghosts within the neighbour list's reach of its
    cut faces, its block of the gas grid (one ghost layer, and the mollifier's margins beyond
    the cuts for the coupling's fields), and the bins over its block and ghost window."""
    widened = rank_widening(case, decomposition, rank)
    cells, margined = [], []
    for d, (first, end) in enumerate(decomposition.cell_range(rank)):
        n = end - first
        cells.append(n)
        margined.append(n + 2 * MOLLIFIER_MARGIN_CELLS if decomposition.blocks[d] > 1 else n)
    bytes_ = estimate_bytes(case, math.ceil(own_particles * widened))
    block_fraction = math.prod(cells) / math.prod(case.cells)
    if case.gas.enabled:
        other_fields = GAS_BYTES_PER_CELL - 8 * COUPLING_FIELDS
        bytes_["domain.cells"] = ghosted_cells(cells) * other_fields + ghosted_cells(margined) * 8 * COUPLING_FIELDS
    bytes_["domain.length"] = math.ceil(bin_count(case) * block_fraction * widened) * BYTES_PER_BIN
    return bytes_


def preflight(case: Case, particle_count: int, ranks: int = 1, shares=None, decomposition=None) -> None:
    """Raise CaseError if the run cannot fit in this machine's memory or the core's indices.
    On several ranks: what the ranks on this node need together (from each rank's particle
    count and the split, where given), and each rank's indices."""
    parts = node_estimate(case, particle_count, ranks, shares, decomposition)
    need = sum(parts.values())
    available, installed = machine_memory()
    if need > available:
        key = max(parts, key=parts.get)
        raise CaseError(key, _value_of(case, key, particle_count),
                        f"{'the run needs' if ranks == 1 else f'the {ranks_on_this_node(ranks)} of {ranks} ranks on this node need'} "
                        f"about {need / GIB:.3g} GiB ({particle_count:,} particles: "
                        f"{parts['particles'] / GIB:.3g} GiB, gas cells: {parts['domain.cells'] / GIB:.3g} GiB, "
                        f"neighbour bins: {parts['domain.length'] / GIB:.3g} GiB), more than the "
                        f"{available / GIB:.3g} GiB available ({installed / GIB:.3g} GiB installed)")
    if shares is not None and decomposition is not None and ranks > 1:
        largest = max(shares[r] * rank_widening(case, decomposition, r) for r in range(ranks))
    else:
        largest = particle_count / ranks * RANK_SHARE_MARGIN
    if largest > MAX_INDEX:
        raise CaseError("particles", particle_count, f"at most {MAX_INDEX:,} particles per rank (32-bit indices in the core)")
    bins = bin_count(case)
    if bins > MAX_INDEX:
        raise CaseError("domain.length", case.box_length[:case.dimension],
                        f"holds {bins:,} neighbour-search bins, more than {MAX_INDEX:,} (32-bit indices in the core)")
