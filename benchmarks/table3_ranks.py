"""The particles of the paper's Table 3 bed (34,645,976, no gas) started on the ranks of
`mpirun -np N` and advanced a few steps: start-up seconds, seconds per step and peak memory
per rank (each rank builds only its own share of the lattice).

    mpirun -np 2 python benchmarks/table3_ranks.py [STEPS] [JSON]
"""

import json
import sys
import time

from fluidbed import Case, Simulation
from fluidbed.bench.machine import machine_record


def memory_kib() -> dict:
    with open("/proc/self/status") as f:
        fields = dict(line.split(":", 1) for line in f if line.startswith(("VmHWM", "VmRSS")))
    return {k: int(v.split()[0]) for k, v in fields.items()}


def main():
    steps = int(sys.argv[1]) if len(sys.argv) > 1 else 10
    t0 = time.perf_counter()
    case = Case.load("3D", ["gas.enabled=false", "analysis.enabled=false", "time.integrator='verlet'"])
    sim = Simulation(case)
    built = time.perf_counter() - t0
    after_build = memory_kib()
    sim._core.advance(1)  # the first list build after the start
    t1 = time.perf_counter()
    sim._core.advance(steps)
    seconds = time.perf_counter() - t1
    record = {"rank": sim.ranks.rank, "ranks": sim.ranks.size, "particles_total": sim.particle_count,
              "particles_own": sim.particles.count, "rows_with_ghosts": sim._core.count,
              "start_seconds": built, "seconds_per_step": seconds / steps, "steps": steps,
              "memory_after_start_kib": after_build, "memory_end_kib": memory_kib(),
              "bytes_per_own_particle": sim.memory_bytes / sim.particles.count,
              "exchange": sim._core.exchange_traffic}
    records = sim.ranks.comm.gather(record, root=0) if sim.ranks.several else [record]
    if sim.ranks.root:
        out = {"meta": machine_record(), "ranks": records}
        print(json.dumps(out, indent=1))
        if len(sys.argv) > 2:
            open(sys.argv[2], "w").write(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
