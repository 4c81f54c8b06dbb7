"""A scaling model of the coupled solver (velocity Verlet, 5 particle steps per gas step, one
thread per rank) for P = 64, 512 and 4,096 ranks, on three sets of beds at Table 3's resolution:
- the Table 3 bed itself (34,645,976 particles, 384 x 192 x 192 cells), strong scaling;
- the paper's scale-up figure, "more than 85 % scale-up efficiency with 382 million particles on
  up to 4096 cores" (§4): a bed of Table 3's height and resolution 3.33 times as wide each way
  (385 M particles, 384 x 640 x 640 cells), on 512 and 4,096 ranks;
- weak scaling at that bed's load per rank on 4,096 ranks (94,000 particles, 384 x 10 x 10
  cells): beds widened with the rank count, from 64 to 4,096 ranks.
Efficiency is the ideal step (the bed's one-rank work over P) over the modelled one. The model is
the particle phase of particle_scaling_model.py plus, per gas step, the gas solver's
work on a block, the coupling's work per particle, and their messages (ghost-layer fills, the
line solves' redistributions along cut directions, the pressure solve's transposes or hypre's
iterations, the mollifier's margin folds, the diagnostics' reductions).

Measured inputs (one thread, 2-core AMD EPYC test machine, 2026-12-16; benchmarks/README.md):
  GAS_CELL_SECONDS        the gas step per cell on one thread (3-D, FFT pressure): 2.30e-7 s
  COUPLING_PARTICLE_SECONDS  interpolation + mollification per particle and gas step (3-D):
                          1.70e-6 s (mollification 1.55e-6: the 3-D kernel reaches 125+ cells)
Counted from the code (cpp/gas/gas_solver.cpp, coupling/block_mollifier.cpp, per gas step
with 2 sub-iterations): FILLS one-layer ghost fills of a field, LINE_SWEEPS redistributions of a
face field along each cut direction (the semi-implicit viscous lines, there and back), 2
pressure solves, 5 mollified fields folded over MARGIN layers, REDUCTIONS allreduces.
Assumed network (a typical cluster's): latency 2 us per message, 10 GB/s per rank; a reduction
takes 2 log2(P) latencies; an all-to-all among m ranks m latencies plus its volume.

    python benchmarks/coupled_scaling_model.py
"""

from __future__ import annotations

import math

from particle_scaling_model import LATENCY, BANDWIDTH, TABLE3, VARIANTS, Bed, lateral_blocks, step_seconds

# The paper's scale-up bed: Table 3's height, 10/3 of its width along y and z.
SCALE_UP = Bed("385 M (the paper's 382 M)", (326, 1087, 1087), (384, 640, 640))
SUBSTEPS = 5
GAS_CELL_SECONDS = 2.30e-7       # 96 x 48 x 48 cells, walled x, periodic y, z: 50.9 ms per step
COUPLING_PARTICLE_SECONDS = 1.70e-6  # Table 3 at 16 x 16 lateral cells, 237,654 particles
FILLS = 40
LINE_SWEEPS = 2 * 3 * 2          # sub-iterations x components x (there and back)
REDUCTIONS = 12
MARGIN = 4
HYPRE_ITERATIONS = 15            # PCG iterations per solve at 1e-10 (benchmarks/README.md)
MIN_BLOCK_CELLS = 4              # the mollifier's reach at dx = dy (coupling/block_mollifier.cpp)
BED_FRACTION = 0.5               # the packed bed's share of the box height (0.075 of 0.15 m)


def weak_bed(ranks: int) -> Bed:
    """SCALE_UP's load per rank at 4,096 ranks (blocks of 384 x 10 x 10 cells) on `ranks`."""
    _, py, pz = lateral_blocks(ranks)
    per_block = SCALE_UP.sites[1] / 64
    return Bed(f"{ranks} x SCALE_UP/4096", (326, round(py * per_block), round(pz * per_block)), (384, 10 * py, 10 * pz))


def valid(blocks, bed: Bed = TABLE3) -> bool:
    return all(bed.cells[d] // blocks[d] >= MIN_BLOCK_CELLS for d in range(3) if blocks[d] > 1)


def splits(ranks: int, bed: Bed = TABLE3) -> list:
    """The default lateral split, and where it is too fine for the mollifier, the 3-D split with
    the fewest x cuts that fits (its upper x blocks hold freeboard only)."""
    out = [lateral_blocks(ranks)]
    if not valid(out[0], bed):
        for bx in (2, 4, 8, 16):
            lateral = lateral_blocks(ranks // bx)
            if valid((bx, lateral[1], lateral[2]), bed):
                out.append((bx, lateral[1], lateral[2]))
                break
    return out


def gas_step_seconds(ranks: int, blocks, pressure: str, busy_share: float = 1.0, bed: Bed = TABLE3) -> dict:
    """busy_share: the fraction of the ranks holding particles (x cuts leave the freeboard's
    blocks without), whose coupling work grows as it shrinks."""
    cells = [bed.cells[d] / blocks[d] for d in range(3)]
    volume = math.prod(cells)
    faces = [volume / cells[d] for d in range(3)]  # cells on a face normal to d
    cut = [d for d in range(3) if blocks[d] > 1]
    compute = volume * GAS_CELL_SECONDS + (bed.particles / (ranks * busy_share)) * COUPLING_PARTICLE_SECONDS
    halo = FILLS * sum(2 * LATENCY + 2 * 8 * faces[d] / BANDWIDTH for d in cut)
    lines = LINE_SWEEPS * sum(blocks[d] * LATENCY + 8 * volume / BANDWIDTH for d in cut)
    fold = 5 * sum(2 * LATENCY + 2 * 8 * MARGIN * faces[d] / BANDWIDTH for d in cut)
    reduce = (REDUCTIONS + 2) * 2 * math.log2(ranks) * LATENCY  # + the bed height's histogram
    if pressure == "fft":  # four all-to-alls of the block among all ranks per solve
        solve = 4 * (ranks * LATENCY + 16 * volume / BANDWIDTH)
    else:  # per PCG iteration: two reductions and a V-cycle of halo exchanges over its levels
        levels = max(1, int(math.log2(min(cells[d] for d in range(3) if bed.cells[d] > 1))))
        solve = HYPRE_ITERATIONS * (2 * 2 * math.log2(ranks) * LATENCY
                                    + 4 * levels * sum(2 * LATENCY + 16 * faces[d] / BANDWIDTH for d in cut))
    communication = halo + lines + fold + reduce + 2 * solve
    return {"compute": compute, "communication": communication, "pressure": 2 * solve}


def coupled_efficiency(ranks: int, blocks, pressure: str, ghost_cost: float, depth: float, bed: Bed = TABLE3) -> dict:
    # x cuts: only the blocks below the bed's top hold particles, each a larger share
    busy = max(1, math.ceil(blocks[0] * BED_FRACTION))
    particles = step_seconds(ranks * busy // blocks[0], (1, blocks[1], blocks[2]), ghost_cost, depth, bed)
    gas = gas_step_seconds(ranks, blocks, pressure, busy / blocks[0], bed)
    gas_step = SUBSTEPS * particles["step"] + gas["compute"] + gas["communication"]
    one = step_seconds(1, (1, 1, 1), ghost_cost, depth, bed)
    gas_one = gas_step_seconds(1, (1, 1, 1), pressure, bed=bed)
    ideal = (SUBSTEPS * one["compute"] + gas_one["compute"]) / ranks
    return {"blocks": blocks, "valid": valid(blocks, bed), "gas_step": gas_step, "pressure": gas["pressure"],
            "particle_communication": SUBSTEPS * particles["communication"],
            "communication": SUBSTEPS * particles["communication"] + gas["communication"],
            "efficiency": ideal / gas_step}


def rows(ranks: int, bed: Bed) -> None:
    for blocks in splits(ranks, bed):
        # the FFT across ranks needs x uncut and an x-plane per rank (384): else hypre applies
        fft = blocks[0] == 1 and ranks <= bed.cells[0]
        for pressure in (("fft", "hypre") if fft else ("hypre",)):
            for variant, cost, depth in VARIANTS:
                r = coupled_efficiency(ranks, blocks, pressure, cost, depth, bed)
                print(f"{ranks:6d} {bed.particles / 1e6:8.1f} {'x'.join(map(str, bed.cells)):12s} "
                      f"{'x'.join(map(str, r['blocks'])):10s} {'yes' if r['valid'] else 'no':5s} "
                      f"{pressure:8s} {variant:12s} {1e3 * r['gas_step']:13.2f} {1e3 * r['communication']:9.2f} "
                      f"{1e3 * r['particle_communication']:9.2f} {1e3 * r['pressure']:8.2f} "
                      f"{r['efficiency']:10.2f}")


def main() -> None:
    header = (f"{'ranks':>6s} {'M parts':>8s} {'cells':12s} {'blocks':10s} {'runs':5s} {'pressure':8s} "
              f"{'ghosts':12s} {'gas step [ms]':>13s} {'comm [ms]':>9s} {'particles':>9s} {'pressure':>8s} "
              f"{'efficiency':>10s}")
    for title, beds in (("Table 3, strong scaling", [(r, TABLE3) for r in (64, 512, 4096)]),
                        ("the paper's scale-up bed", [(r, SCALE_UP) for r in (512, 4096)]),
                        ("weak scaling at its load per rank", [(r, weak_bed(r)) for r in (64, 512, 4096)])):
        print(f"{title}:")
        print(header)
        for ranks, bed in beds:
            rows(ranks, bed)


if __name__ == "__main__":
    main()
