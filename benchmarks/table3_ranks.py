"""The paper's Table 3 bed (34,645,976 particles) started on the ranks of `mpirun -np N` and
advanced a few steps: start-up seconds, seconds per step and peak memory per rank (each rank
builds only its own share of the lattice). Without --gas the particles alone (STEPS particle
steps); with --gas the coupled bed (STEPS gas steps). The coupled run skips the memory check:
its estimate (27 GiB for 2 ranks) exceeds this 24 GB machine, and measuring what the run takes
is the point (the check's margins are compared with the measurement in benchmarks/README.md).

    mpirun -np 2 python benchmarks/table3_ranks.py [STEPS] [JSON] [--gas] [--write DIR] [--case NAME]

With --write DIR the run goes into the run directory DIR; after the timed steps every rank
writes its part of a checkpoint and of a snapshot (seconds and peak memory recorded). With
--restart DIR the ranks continue that run instead: the seconds and the peak memory of the
restart (each rank reads only its own rows, chunk by chunk), then STEPS timed steps.

    mpirun -np 2 python benchmarks/table3_ranks.py 1 JSON --gas --restart DIR
"""

import json
import sys
import time
from pathlib import Path

from fluidbed import Case, Simulation
from fluidbed.bench.machine import machine_record
from fluidbed.parallel import world


def memory_kib() -> dict:
    with open("/proc/self/status") as f:
        fields = dict(line.split(":", 1) for line in f if line.startswith(("VmHWM", "VmRSS")))
    return {k: int(v.split()[0]) for k, v in fields.items()}


def written(sim, run_dir) -> dict:
    """Seconds and peak memory of writing a checkpoint and a snapshot."""
    sim.run_dir = run_dir
    out = {}
    for name, write in (("checkpoint", sim.write_checkpoint), ("snapshot", sim.write_snapshot)):
        sim.ranks.comm.Barrier()
        t0 = time.perf_counter()
        write()
        sim.ranks.comm.Barrier()
        out[f"{name}_seconds"] = time.perf_counter() - t0
        out[f"memory_after_{name}_kib"] = memory_kib()
    out["files_bytes"] = sum(f.stat().st_size for f in run_dir.rglob("*.h5"))
    return out


def option(argv: list, name: str):
    """The value after --name (removed from argv), or None."""
    if name not in argv:
        return None
    at = argv.index(name)
    value = argv[at + 1]
    del argv[at:at + 2]
    return value


def main():
    argv = sys.argv[1:]
    run_dir, restart_dir = option(argv, "--write"), option(argv, "--restart")
    run_dir = Path(run_dir) if run_dir else None
    case_name = option(argv, "--case") or "3D"  # another case for a quick try of the script (demo-3d)
    args = [a for a in argv if a != "--gas"]
    gas = "--gas" in argv
    steps = int(args[0]) if args else 10
    t0 = time.perf_counter()
    settings = ["analysis.enabled=false", "time.integrator='verlet'", "output.snapshot_interval=0"]
    settings += ["numerics.sort_interval=1"] if gas else ["gas.enabled=false"]
    case = Case.load(case_name, settings)
    if gas:
        import fluidbed.simulation.simulation as simulation_module

        simulation_module.preflight = lambda *args, **kwargs: None
    sim = Simulation.restart(restart_dir) if restart_dir else Simulation(case, run_dir)
    sim.run_dir = None  # the timed steps write nothing (run() ends with a snapshot and a checkpoint otherwise)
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
    if restart_dir:
        record["restarted_from"] = restart_dir
    if run_dir is not None:
        record.update(written(sim, run_dir))
    ranks = world()
    records = ranks.comm.gather(record, root=0) if ranks.several else [record]
    if ranks.root:
        out = {"meta": machine_record(), "ranks": records}
        print(json.dumps(out, indent=1))
        if len(args) > 1:
            open(args[1], "w").write(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
