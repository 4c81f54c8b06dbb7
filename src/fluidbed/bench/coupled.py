"""Coupled solver throughput: particle-steps per second and seconds per simulated second.

Workloads:
  R3        the paper's R3 bed: 212,552 particles, 384 x 384 cells, U_in = 5 U_mf
  quasi2d   a well-known open code's quasi-2-D fluidized-bed example: 256 x 256 x 1 cells of
            4e-4 m, 127,008 particles of 200 um, 2600 kg/m^3, simple-cubic at solid fraction 0.5
            up to 0.0512 m, one particle thick (2.19e-4 m), e = 0.8, collision time 1.5e-4 s,
            dt = 1e-5 s, gas 1.2 kg/m^3 and 1.8e-5 Pa s entering at 0.1 m/s
  3D-slab   the 3-D bed of Table 3 at the paper's resolution on 1/36 of its lateral area:
            0.15 x 0.0125 x 0.0125 m, 384 x 32 x 32 cells, 950,616 particles, U_in = 5 U_mf
  demo-2d   the small built-in bed (1,066 particles, 76 x 24 cells): what a gas step costs
            beyond its particles (the fixed cost of small parameter studies)
The time in each part of the coupled step (interpolation, particles, mollification, gas) is
reported as a share. Under `mpirun -np N fluidbed bench coupled` the bed and the gas grid are
decomposed (lateral cuts); the time is the slowest rank's, the shares rank 0's (the parts then
include the waits for the other ranks), and the numbers count all ranks' particles; the time
rank 0 spends in MPI calls (the grid's and the particles') is reported as shares too.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from .. import _core
from ..case import Case
from .machine import machine_record


def workload_case(name: str, substeps: int, integrator: str = "rk2", overrides=()) -> Case:
    # the gas step fixed: a workload of whole gas steps of `substeps` particle steps each
    common = [f"time.particle_substeps={substeps}", "time.gas_cfl_limit=0", "analysis.enabled=false",
              f"time.integrator='{integrator}'"]
    if name in ("R3", "demo-2d"):
        return Case.load(name, [*common, *overrides])
    if name == "3D-slab":
        return Case.load("3D", ["domain.length=[0.15, 0.0125, 0.0125]", "domain.cells=[384, 32, 32]", *common,
                                *overrides])
    d, dt = 2e-4, 1e-5
    # stiffness from the contact duration t_c = 1.5e-4 s (e = 0.8 shortens it slightly: ignored)
    return Case.from_dict({
        "name": "quasi2d", "analysis": {"enabled": False},
        "domain": {"dimension": 2, "length": [0.1024, 0.1024], "cells": [256, 256], "thickness": 2.19e-4},
        "gas": {"density": 1.2, "viscosity": 1.8e-5, "inlet_velocity": 0.1},
        "particles": {"diameter": d, "density": 2600.0, "restitution": 0.8,
                      "initial": {"solid_fraction": 0.5, "height": 0.0512}},
        "time": {"time_step": dt, "collision_time_ratio": 1.5e-4 / dt * 2 / 3.141592653589793,
                 "particle_substeps": substeps, "integrator": integrator}}).with_overrides(overrides)


def measure(name: str, threads: int, substeps: int, warmup: int, gas_steps: int, integrator: str = "rk2",
            overrides=()) -> dict:
    from ..simulation import Simulation

    _core.set_threads(threads)
    sim = Simulation(workload_case(name, substeps, integrator, overrides))
    sim.run(steps=warmup * substeps, progress=False)
    sim.coupling.reset_seconds()
    ranks = sim.ranks
    if ranks.several:
        ranks.comm.Barrier()
    communication = _communication_seconds(sim)
    t0 = time.perf_counter()
    sim.run(steps=gas_steps * substeps, progress=False)
    seconds = time.perf_counter() - t0
    communication = {k: v - communication[k] for k, v in _communication_seconds(sim).items()}
    if ranks.several:
        from mpi4py import MPI

        seconds = ranks.comm.allreduce(seconds, op=MPI.MAX)
    n = sim.particle_count
    steps = gas_steps * substeps
    parts = dict(sim.coupling.seconds)
    parts["other (Python)"] = seconds - sum(parts.values())
    return {"workload": name, "integrator": integrator, "threads": threads, "ranks": ranks.size,
            "pressure_solver": sim.coupling.gas.pressure_solver, "overrides": list(overrides),
            "particles": n, "cells": sim.case.cells,
            "particle_substeps": substeps, "particle_steps": steps, "seconds": seconds,
            "particle_steps_per_second": n * steps / seconds,
            "seconds_per_particle_step": seconds / steps,
            "seconds_per_gas_step": seconds / gas_steps,
            "seconds_per_simulated_second": seconds / (steps * sim.time_step),
            "share": {k: v / seconds for k, v in parts.items()},
            "bytes_per_particle": ranks.total(sim.memory_bytes) / n,
            "communication_share": {k: v / seconds for k, v in communication.items()}}


def _communication_seconds(sim) -> dict:
    """Rank 0's seconds so far in MPI calls: the grid's (halos, folds, transposes, sums) and the
    particles' (migration, ghosts, and the step's reductions, which wait for the slowest rank)."""
    traffic = sim._core.exchange_traffic
    return {"grid": _core.grid_communication_seconds(), "particle exchanges": traffic["seconds"],
            "particle reductions": traffic["reduction_seconds"]}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="fluidbed bench coupled", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--workloads", nargs="+", default=["R3", "quasi2d"], choices=["R3", "quasi2d", "3D-slab", "demo-2d"])
    parser.add_argument("--threads", nargs="+", type=int, default=[1, 2])
    parser.add_argument("--substeps", nargs="+", type=int, default=[5])
    parser.add_argument("--integrators", nargs="+", default=["rk2"], choices=["rk2", "verlet"])
    parser.add_argument("--warmup", type=int, default=4, help="gas steps before timing")
    parser.add_argument("--gas-steps", type=int, default=20, help="timed gas steps")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="a case key of every workload, e.g. gas.pressure_solver='hypre'")
    parser.add_argument("--json", type=Path)
    args = parser.parse_args(argv)
    results = []
    for name in args.workloads:
        for substeps in args.substeps:
          for integrator in args.integrators:
            for threads in args.threads:
                r = measure(name, threads, substeps, args.warmup, args.gas_steps, integrator, args.overrides)
                results.append(r)
                if not _on_root():
                    continue
                share = ", ".join(f"{k} {100 * v:.0f} %" for k, v in r["share"].items())
                print(f"{name:8s} {integrator:6s} ranks {r['ranks']} thr {threads} substeps {substeps}: {r['particle_steps_per_second']:.3e} particle-steps/s, "
                      f"{r['seconds_per_particle_step']:.4f} s per particle step, "
                      f"{1e3 * r['seconds_per_gas_step']:.3g} ms per gas step, "
                      f"{r['seconds_per_simulated_second'] / 60:.1f} min per simulated second [{share}]", flush=True)
                if r["ranks"] > 1:
                    waits = ", ".join(f"{k} {100 * v:.1f} %" for k, v in r["communication_share"].items())
                    print(f"{'':8s} in MPI calls on rank 0 (within the parts above): {waits}", flush=True)
    if args.json and _on_root():
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"meta": machine_record(), "results": results}, indent=1))
    return 0


def _on_root() -> bool:
    from ..parallel import world

    return world().root


if __name__ == "__main__":
    raise SystemExit(main())
