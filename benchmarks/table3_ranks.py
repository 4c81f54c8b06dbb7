"""The paper's Table 3 bed (34,645,976 particles) started on the ranks of `mpirun -np N` and
advanced a few steps: start-up seconds, seconds per step and peak memory per rank (each rank
builds only its own share of the lattice). Without --gas the particles alone (STEPS particle
steps); with --gas the coupled bed (STEPS gas steps). The coupled run skips the memory check:
its estimate (27 GiB for 2 ranks) exceeds this 24 GB machine, and measuring what the run takes
is the point (the check's margins are compared with the measurement in benchmarks/README.md).

    mpirun -np 2 python benchmarks/table3_ranks.py [STEPS] [JSON] [--gas]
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
    args = [a for a in sys.argv[1:] if a != "--gas"]
    gas = "--gas" in sys.argv
    steps = int(args[0]) if args else 10
    t0 = time.perf_counter()
    settings = ["analysis.enabled=false", "time.integrator='verlet'", "output.snapshot_interval=0"]
    settings += ["numerics.sort_interval=1"] if gas else ["gas.enabled=false"]
    case = Case.load("3D", settings)
    if gas:
        import fluidbed.simulation.simulation as simulation_module

        simulation_module.preflight = lambda *args, **kwargs: None
    sim = Simulation(case)
    built = time.perf_counter() - t0
    after_build = memory_kib()
    unit = case.time.particle_substeps if gas else 1
    sim.run(steps=unit, progress=False) if gas else sim._core.advance(1)  # the first list build after the start
    t1 = time.perf_counter()
    if gas:
        sim.run(steps=steps * unit, progress=False)
    else:
        sim._core.advance(steps)
    seconds = time.perf_counter() - t1
    record = {"rank": sim.ranks.rank, "ranks": sim.ranks.size, "particles_total": sim.particle_count,
              "particles_own": sim.particles.count, "rows_with_ghosts": sim._core.count,
              "start_seconds": built, "seconds_per_step": seconds / steps, "steps": steps,
              "step": "gas step (5 particle steps)" if gas else "particle step",
              "coupled_seconds": dict(sim.coupling.seconds) if gas else None,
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
