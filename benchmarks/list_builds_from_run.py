"""Where a developed bed's particle steps go: a copy of a run's latest checkpoint continued for a
few steps (analyses and outputs off), timing the steps, the neighbour-list builds and the parts
of the coupled step. A list build in a bubbling bed comes every few steps (docs/particles.md),
which a settling benchmark does not show.

    python benchmarks/list_builds_from_run.py RUN_DIR [--steps N] [--threads T] [--skin S] [--json OUT]

The run directory is only read (its checkpoint is copied to a temporary directory first).
"""

import argparse
import json
import shutil
import tempfile
import time
from pathlib import Path

from fluidbed import _core
from fluidbed.bench.machine import machine_record
from fluidbed.simulation import Simulation

WARMUP_STEPS = 50  # the restart's first build and the first gas steps, not timed


def copy_latest_state(run: Path, into: Path) -> None:
    """The case, the run record and the latest checkpoint of `run` (with its analyses' state)."""
    (into / "checkpoints").mkdir()
    for name in ("case.toml", "fluidbed-run.json"):
        shutil.copy(run / name, into / name)
    checkpoint = sorted((run / "checkpoints").glob("checkpoint_*.h5"))[-1]
    shutil.copy(checkpoint, into / "checkpoints" / checkpoint.name)


def measure(run: Path, steps: int, threads: int, skin: float | None) -> dict:
    _core.set_threads(threads)
    overrides = ["analysis.enabled=false", "output.snapshot_interval=1e9", "output.checkpoint_interval=1e9",
                 f"numerics.threads={threads}"]  # the run's own count would otherwise hold
    if skin is not None:
        overrides.append(f"numerics.neighbor_skin={skin}")
    with tempfile.TemporaryDirectory() as work:
        copy_latest_state(run, Path(work))
        sim = Simulation.restart(work, overrides=overrides)
        sim.run(steps=WARMUP_STEPS, progress=False)
        core = sim._core
        builds, build_seconds = core.list_builds, core.list_build_seconds
        parts = dict(sim.coupling.seconds)
        t0 = time.perf_counter()
        sim.run(steps=steps, progress=False)
        seconds = time.perf_counter() - t0
        builds, build_seconds = core.list_builds - builds, core.list_build_seconds - build_seconds
        parts = {k: v - parts.get(k, 0.0) for k, v in sim.coupling.seconds.items()}
        return {"run": str(run), "time": sim.time, "particles": sim.particle_count, "threads": threads,
                "skin": sim.case.numerics.neighbor_skin, "steps": steps, "seconds": seconds,
                "ms_per_step": 1e3 * seconds / steps, "list_builds": builds,
                "ms_per_build": 1e3 * build_seconds / max(1, builds), "build_share": build_seconds / seconds,
                "parts_seconds": parts}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path)
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--skin", type=float, default=None, help="numerics.neighbor_skin (default: the run's)")
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args(argv)
    result = measure(args.run, args.steps, args.threads, args.skin)
    print(f"{result['particles']} particles at t = {result['time']:.4f} s: {result['ms_per_step']:.2f} ms per step, "
          f"{result['list_builds']} builds in {args.steps} steps, {result['ms_per_build']:.2f} ms each "
          f"({100 * result['build_share']:.0f} % of the steps)")
    if args.json:
        args.json.write_text(json.dumps({"meta": machine_record(), "results": [result]}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
