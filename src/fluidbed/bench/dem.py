"""DEM-only throughput: particle-steps per second for a settling bed (issue workloads).

Workloads, both from the simple-cubic lattice at solid fraction 0.4 on a flat bottom wall,
periodic sideways, d_p = 2.1e-4 m, rho_p = 3300 kg/m^3, e = 0.9, no friction, dt = 2e-5 s and
k from tau_col = 5 dt (k = 3.2 N/m):
  layer  the R3 layer: 652 x 326 sites, one particle thick (212,552 particles)
  3d     100 x 100 x 100 sites (1,000,000 particles)
With --friction MU both take Cundall-Strack tangential springs and rotation, as the peer's
frictional workload (../shared/bench/dem-settle-friction.lammps): Coulomb MU for pairs and the
wall, k_t = 2/7 k, and a tangential dashpot half the normal one.
Each measurement: warm-up steps, then timed steps; the median over repeats is reported.
Under `mpirun -np N fluidbed bench dem` the bed is decomposed (lateral cuts) and the time is the
slowest rank's; exchange_seconds is the slowest rank's time in migration, ghosts and refreshes.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time
from pathlib import Path

from .. import _core
from ..case import Case
from ..parallel.launch import launched_rank
from .machine import machine_record

DT = 2e-5
D = 2.1e-4
RHO = 3300.0


def _stiffness() -> float:
    reduced_mass = 0.5 * math.pi / 6 * RHO * D**3
    return 4.0 * reduced_mass / (5.0 * DT) ** 2


def _restitution_for_damping_factor(factor: float) -> float:
    """e with -2 ln e / sqrt(pi^2 + ln^2 e) = factor (Eq. 15's damping factor)."""
    log_e = -factor * math.pi / math.sqrt(4.0 - factor * factor)
    return math.exp(log_e)


def _friction_keys(friction: float) -> dict:
    """The peer's frictional contact: eta_t = 1/2 eta_n at the same effective mass. fluidbed's
    eta_t = f_t sqrt(2/7 m_ab * 2/7 k) = 2/7 f_t sqrt(m_ab k), so f_t = 7/4 of the normal factor."""
    if friction == 0.0:
        return {}
    log_e = math.log(0.9)
    normal_factor = -2.0 * log_e / math.sqrt(math.pi**2 + log_e**2)
    return {"friction": friction, "wall_friction": friction, "tangential_stiffness": 2.0 / 7.0 * _stiffness(),
            "tangential_restitution": _restitution_for_damping_factor(1.75 * normal_factor)}


def workload_case(name: str, integrator: str, friction: float = 0.0) -> Case:
    common = {"particles": {"diameter": D, "density": RHO, "restitution": 0.9, "stiffness": _stiffness(),
                            **_friction_keys(friction)},
              "time": {"time_step": DT, "integrator": integrator, "end_time": 0.0}}
    if name == "layer":
        return Case.load("R3").with_overrides([f"time.time_step={DT}", f"particles.stiffness={_stiffness()}",
                                               f"time.integrator='{integrator}'", "gas.enabled=false"]
                                              + [f"particles.{k}={v}" for k, v in _friction_keys(friction).items()])
    s = D * (math.pi / 2.4) ** (1 / 3)
    side = 100 * s
    height = 100 * s + 1e-12
    return Case.from_dict({"name": "bench-3d",
                           "domain": {"dimension": 3, "length": [1.1 * height, side, side], "cells": [50, 45, 45]},
                           "particles": {**common["particles"], "initial": {"height": height}},
                           "gas": {"enabled": False},
                           "time": common["time"]})


def measure(name: str, integrator: str, threads: int, warmup: int, steps: int, friction: float = 0.0) -> dict:
    """One timed run; under `mpirun -np N` every rank takes its block's particles and the time
    is the slowest rank's."""
    from ..simulation import Simulation

    _core.set_threads(threads)
    sim = Simulation(workload_case(name, integrator, friction))
    ranks, core = sim.ranks, sim._core
    core.advance(warmup)
    builds = core.list_builds
    before = core.exchange_traffic
    if ranks.several:
        ranks.comm.Barrier()
    t0 = time.perf_counter()
    core.advance(steps)
    seconds = time.perf_counter() - t0
    after = core.exchange_traffic
    n = sim.particle_count
    timed = core.step_diagnostics()  # the timed steps: what was simulated, to compare with the peer
    from_all = (lambda v: ranks.comm.allreduce(v)) if ranks.several else (lambda v: v)
    if ranks.several:
        from mpi4py import MPI

        seconds = ranks.comm.allreduce(seconds, op=MPI.MAX)
        exchange = ranks.comm.allreduce(after["seconds"] - before["seconds"], op=MPI.MAX)
    else:
        exchange = 0.0
    return {"workload": name, "integrator": integrator, "friction": friction, "ranks": ranks.size, "threads": threads, "particles": n,
            "steps": steps, "seconds": seconds, "particle_steps_per_second": n * steps / seconds,
            "exchange_seconds": exchange, "exchange_share": exchange / seconds,
            "ghosts_per_build": from_all(after["ghosts"] - before["ghosts"]) / max(1, core.list_builds - builds),
            "migrated": from_all(after["migrated"] - before["migrated"]),
            "bytes_per_particle": from_all(sim.memory_bytes) / n, "list_builds": core.list_builds - builds,
            "list_builds_total": core.list_builds,
            "neighbor_entries_per_particle": from_all(core.neighbor_entries) / n,
            "final_kinetic_energy": float(timed["kinetic_energy"][-1]),
            # fluidbed's compression counts the force range: (d + lambda - distance) / d
            "max_overlap_ratio": float(timed["max_overlap_ratio"].max()),
            "final_overlap_ratio": float(timed["max_overlap_ratio"][-1]),
            "force_range_over_diameter": sim.case.particles.force_range / D}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="fluidbed bench dem", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--workloads", nargs="+", default=["layer", "3d"], choices=["layer", "3d"])
    parser.add_argument("--integrators", nargs="+", default=["rk2", "verlet"], choices=["rk2", "verlet"])
    parser.add_argument("--threads", nargs="+", type=int, default=[1, 2])
    parser.add_argument("--warmup", type=int, default=200)
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--friction", type=float, default=0.0,
                        help="Coulomb friction of pairs and wall, with rotation (0: the paper's frictionless spheres)")
    parser.add_argument("--json", type=Path, help="write the results to this JSON file")
    args = parser.parse_args(argv)

    results = []
    root = launched_rank() == 0
    say = print if root else (lambda *a, **k: None)
    say(f"{'workload':8s} {'integ':6s} {'thr':>3s} {'particles':>10s} {'p-steps/s (median)':>19s} "
          f"{'spread':>14s} {'B/particle':>10s} {'builds':>6s}")
    for name in args.workloads:
        for integrator in args.integrators:
            for threads in args.threads:
                runs = [measure(name, integrator, threads, args.warmup, args.steps, args.friction)
                        for _ in range(args.repeats)]
                rates = [r["particle_steps_per_second"] for r in runs]
                best = dict(runs[0], particle_steps_per_second=statistics.median(rates), all_rates=rates)
                results.append(best)
                say(f"{name:8s} {integrator:6s} {threads:3d} {best['particles']:10,d} {best['particle_steps_per_second']:19.3e} "
                      f"{min(rates):.2e}-{max(rates):.2e} {best['bytes_per_particle']:10.1f} {best['list_builds']:6d}", flush=True)
    if args.json and root:
        meta = {**machine_record(), "warmup": args.warmup, "steps": args.steps, "repeats": args.repeats}
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"meta": meta, "results": results}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
