"""A scaling model of the particle phase of Table 3 (34,645,976 particles, velocity Verlet, one
thread per rank), built from what was measured on the 2-core test machine, for P = 64, 512 and
4,096 ranks: per-rank compute, ghost rows, ghost refreshes, list rebuilds and the step's
reductions. The gas phase and the coupling are added in coupled_scaling_model.py.

Measured inputs (benchmarks/README.md, 2026-12-16, 2-core AMD EPYC):
  ROW_SECONDS     17.0 ns per row and step: 1,000,000 particles in 17.0 ms on one thread
                  (ghost rows cost the same per row on two ranks: 530,000 rows in 9.5 ms)
  BUILD_SECONDS   about 9 ms more per build for 530,000 rows (1.7e-8 s per row), every
                  BUILD_EVERY = 36 steps (14 builds in 500 steps, the 3-D settling bed)
  GHOST_DEPTH     ghosts are the particles within the list's reach of a neighbour's block:
                  reach = 2 r + force range + skin = 1.23 lattice spacings (measured: one
                  lattice layer per face, 40,000 ghosts on two ranks with two seams each
                  through a 100 x 100-site face; a face between layers takes one or two)
Assumed network (a typical cluster's): latency 2 us per message, 10 GB/s per rank; a
reduction takes 2 log2(P) latencies.

    python benchmarks/particle_scaling_model.py
"""

from __future__ import annotations

import math
from dataclasses import dataclass

ROW_SECONDS = 17.0e-9
BUILD_ROW_SECONDS = 9e-3 / 530_000
BUILD_EVERY = 36
GHOST_DEPTH_SPACINGS = 1.23
LATENCY = 2e-6
BANDWIDTH = 10e9

SPACING = 2.2972e-4            # lattice spacing of Table 3 [m]


@dataclass(frozen=True)
class Bed:
    """A packed bed at Table 3's resolution: lattice sites along x (its height), y, z, and the
    gas grid over the box (twice the bed's height)."""
    name: str
    sites: tuple
    cells: tuple

    @property
    def particles(self) -> int:
        return math.prod(self.sites)

    @property
    def extent(self) -> tuple:
        return tuple(n * SPACING for n in self.sites)


TABLE3 = Bed("Table 3", (326, 326, 326), (384, 192, 192))  # 34,645,976 particles
N = TABLE3.particles
BED = TABLE3.extent


def lateral_blocks(ranks: int) -> tuple[int, int, int]:
    """The default split: lateral cuts only, as square as the count allows (y first)."""
    py = 2 ** math.ceil(math.log2(ranks) / 2)
    return 1, py, ranks // py


def bed_blocks(ranks: int, bed: Bed = TABLE3) -> tuple[int, int, int]:
    """Cube-like blocks of the bed itself (an ideal 3-D cut of the particle region)."""
    p = [1, 1, 1]
    for _ in range(int(math.log2(ranks))):
        d = max(range(3), key=lambda k: bed.extent[k] / p[k])
        p[d] *= 2
    return tuple(p)


def step_seconds(ranks: int, blocks, ghost_cost: float = 1.0, depth_spacings: float = GHOST_DEPTH_SPACINGS,
                 bed: Bed = TABLE3) -> dict:
    """ghost_cost: a ghost row's compute relative to an own row (measured: 1, since ghosts are
    integrated and swept like own rows); depth_spacings: the ghost layer beyond a cut face."""
    size = [bed.extent[d] / blocks[d] for d in range(3)]
    depth = depth_spacings * SPACING
    own = bed.particles / ranks
    grown = math.prod(size[d] + (2 * depth if blocks[d] > 1 else 0.0) for d in range(3))
    ghosts = own * (grown / math.prod(size) - 1.0)
    cut = sum(1 for b in blocks if b > 1)
    rows = own + ghost_cost * ghosts
    compute = rows * ROW_SECONDS + (own + ghosts) * BUILD_ROW_SECONDS / BUILD_EVERY
    refresh = cut * LATENCY + 48.0 * ghosts / BANDWIDTH  # one stage per cut direction, 6 doubles a ghost
    rebuild = (2 * cut * LATENCY + 56.0 * ghosts / BANDWIDTH) / BUILD_EVERY  # counts, then borders
    reduce = 2 * math.log2(ranks) * LATENCY
    total = compute + refresh + rebuild + reduce
    ideal = bed.particles * ROW_SECONDS * (1 + BUILD_ROW_SECONDS / ROW_SECONDS / BUILD_EVERY) / ranks
    return {"blocks": blocks, "own": own, "ghosts_per_own": ghosts / own, "compute": compute,
            "communication": refresh + rebuild + reduce, "step": total, "efficiency": ideal / total}


# What the code does now (a ghost row costs an own row: it is integrated and swept like one),
# and ghosts that cost a fifth of an own row (not integrated, only read as partners).
VARIANTS = (("as built", 1.0, GHOST_DEPTH_SPACINGS), ("lean ghosts", 0.2, GHOST_DEPTH_SPACINGS))


def main() -> None:
    print(f"{'ranks':>6s} {'split':8s} {'ghosts':12s} {'blocks':10s} {'own/rank':>9s} {'ghosts/own':>10s} "
          f"{'step [ms]':>9s} {'comm [ms]':>9s} {'efficiency':>10s}")
    for ranks in (64, 512, 4096):
        for name, split in (("lateral", lateral_blocks), ("bed 3-D", bed_blocks)):
            for variant, cost, depth in VARIANTS:
                r = step_seconds(ranks, split(ranks), cost, depth)
                print(f"{ranks:6d} {name:8s} {variant:12s} {'x'.join(map(str, r['blocks'])):10s} {r['own']:9.0f} "
                      f"{r['ghosts_per_own']:10.2f} {1e3 * r['step']:9.3f} {1e3 * r['communication']:9.4f} "
                      f"{r['efficiency']:10.2f}")


if __name__ == "__main__":
    main()
