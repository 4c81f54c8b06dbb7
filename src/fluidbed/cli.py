"""Command line: fluidbed run | cases | bench | report."""

from __future__ import annotations

import argparse
import contextlib
import importlib
import logging
import os
import signal
import sys
from pathlib import Path

from .case import BUILTIN, SCHEMA, Case, CaseError
from .case.run_target import check_run_target
from .errors import RunFailure
from .parallel.launch import launched_rank

log = logging.getLogger("fluidbed")


def _setup_logging() -> None:
    """One console handler on the current stderr (main() may be called more than once)."""
    for old in [h for h in log.handlers if getattr(h, "fluidbed_console", False)]:
        log.removeHandler(old)
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("%(levelname)s %(message)s"))
    handler.fluidbed_console = True
    log.addHandler(handler)
    log.setLevel(logging.INFO)


# OpenMP workers that spin between the loops of a step instead of sleeping gained 30-40 % on the
# DEM benchmarks (212,552 and 1,000,000 particles, 2 cores, benchmarks/README.md), but make small
# runs several times slower on a loaded machine: set only for beds of that size, never over the
# user's own setting, and before the core (libgomp) is loaded.
SPIN_FROM_PARTICLES = 200_000
SPIN_COUNT = "3000000"  # the setting the benchmark figures were taken with


def _spin_for(particles: int | None) -> None:
    if particles is not None and particles >= SPIN_FROM_PARTICLES:
        os.environ.setdefault("GOMP_SPINCOUNT", SPIN_COUNT)


def _checkpoint_particles(run_dir: str) -> int | None:
    import h5py

    from .io.checkpoints import latest_checkpoint

    try:
        with h5py.File(latest_checkpoint(run_dir), "r") as f:
            return int(f["id"].shape[0])
    except (OSError, KeyError, TypeError):
        return None


def cmd_run(args) -> int:
    check_run_target(args.end_time, args.steps)  # before anything is built or written
    overrides = list(args.set or [])
    if args.end_time is not None:
        overrides.append(f"time.end_time={args.end_time!r}")
    if args.restart:
        if args.case:
            raise CaseError("case", args.case, "give either a case or --restart RUN_DIR, not both")
        _spin_for(_checkpoint_particles(args.restart))
        from .simulation import Simulation

        sim = Simulation.restart(args.restart, overrides=overrides)
    else:
        if not args.case:
            raise CaseError("case", None, f"give a case file or a built-in case: {', '.join(BUILTIN)}")
        case = Case.load(args.case, overrides)
        _spin_for(case.particle_count)
        from .simulation import Simulation

        run_dir = Path(args.out) if args.out else Path(case.output.directory)
        sim = Simulation(case, run_dir=run_dir, overwrite=args.overwrite)
    try:
        with _stop_on_signals(sim):
            sim.run(steps=args.steps) if args.steps is not None else sim.run()
        if sim.ranks.root:
            print(f"run directory: {sim.run_dir}  (open {sim.run_dir / 'snapshots.xdmf'} in ParaView)")
    finally:
        sim.close()
    if sim.stopped is not None:
        if sim.ranks.root:
            _print_error("stopped", f"{sim.stopped} at step {sim.step} (t = {sim.time:.6g} s), checkpoint written: "
                         f"continue with `fluidbed run --restart {sim.run_dir}`")
        return 128 + STOP_SIGNALS.get(sim.stopped, signal.SIGTERM)
    return 0


STOP_SIGNALS = {"SIGTERM": signal.SIGTERM, "SIGINT": signal.SIGINT}


@contextlib.contextmanager
def _stop_on_signals(sim):
    """SIGTERM (a batch system's notice, `kill`) and a first Ctrl-C stop the run after its
    current chunk of steps with a checkpoint; a second Ctrl-C interrupts at once."""
    def stop(signum, frame):
        name = signal.Signals(signum).name
        if signum == signal.SIGINT and sim.stop_requested:
            raise KeyboardInterrupt
        sim.request_stop(name)
    previous = {s: signal.signal(s, stop) for s in STOP_SIGNALS.values()}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def cmd_cases(args) -> int:
    if args.keys:
        for section, keys in SCHEMA.items():
            print(f"[{section}]" if section else "[top level]")
            for name, key in keys.items():
                print(f"  {name:24s} {key.kind:7s} default {key.default!r:20s} {key.doc}")
        return 0
    if args.show:
        print(Case.load(args.show).to_toml(), end="")
        return 0
    if args.write:
        out = Path(args.write)
        out.mkdir(parents=True, exist_ok=True)
        for name in BUILTIN:
            (out / f"{name}.toml").write_text(Case.load(name).to_toml())
        print(f"wrote {len(BUILTIN)} case files to {out}")
        return 0
    print(f"{'name':9s} {'dim':>3s} {'box [m]':22s} {'cells':16s} {'particles':>11s} {'U_in [m/s]':>10s}  description")
    for name in BUILTIN:
        c = Case.load(name)
        box = " x ".join(f"{x:.4g}" for x in c.box_length[: c.dimension])
        cells = " x ".join(str(n) for n in c.cells[: c.dimension])
        print(f"{name:9s} {c.dimension:3d} {box:22s} {cells:16s} {c.particle_count:11,d} {c.gas.inlet_velocity:10.4g}  {c.description}")
    return 0


def cmd_bench(args) -> int:
    os.environ.setdefault("GOMP_SPINCOUNT", SPIN_COUNT)
    module = importlib.import_module(f"fluidbed.bench.{args.what}")
    return module.main(args.rest)


def cmd_report(args) -> int:
    module = importlib.import_module("fluidbed.report")
    return module.main(args.rest)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="fluidbed", description="Euler-Lagrange simulation of fluidized beds")
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="run a case (a TOML file or a built-in name)")
    run.add_argument("case", nargs="?", help="case file or built-in case name (see `fluidbed cases`)")
    run.add_argument("--out", help="run directory (default: output.directory of the case)")
    run.add_argument("--end-time", type=float, help="simulated time to stop at [s]")
    run.add_argument("--steps", type=int, help="number of particle steps to run instead of --end-time")
    run.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a case key, e.g. particles.restitution=0.8")
    run.add_argument("--restart", metavar="RUN_DIR", help="continue the run in RUN_DIR from its latest checkpoint")
    run.add_argument("--overwrite", action="store_true", help="replace an existing run in the run directory")
    run.set_defaults(func=cmd_run)

    cases = sub.add_parser("cases", help="list the built-in cases")
    cases.add_argument("--show", metavar="NAME", help="print a built-in case as a resolved TOML file")
    cases.add_argument("--write", metavar="DIR", help="write every built-in case as a TOML file into DIR")
    cases.add_argument("--keys", action="store_true", help="list every case key with its default")
    cases.set_defaults(func=cmd_cases)

    bench = sub.add_parser("bench", help="measure throughput (dem, gas, coupled)")
    bench.add_argument("what", choices=["dem", "gas", "coupled"], nargs="?", default="dem")
    bench.add_argument("rest", nargs=argparse.REMAINDER, help="options of the benchmark (--help)")
    bench.set_defaults(func=cmd_bench)

    report = sub.add_parser("report", help="figures and tables of the paper from a run directory "
                            "(--compare: several runs side by side)", add_help=False)
    report.add_argument("rest", nargs=argparse.REMAINDER, help="RUN_DIR [options], or --compare RUN_DIR ... (--help)")
    report.set_defaults(func=cmd_report)
    return parser


def _print_error(kind: str, message) -> None:
    print(f"fluidbed: {kind}: {message}", file=sys.stderr)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["report"]:  # its own options (--compare, --help) go to fluidbed.report
        return cmd_report(argparse.Namespace(rest=argv[1:]))
    args = build_parser().parse_args(argv)
    _setup_logging()
    rank = launched_rank()
    if rank > 0:
        log.setLevel(logging.WARNING)  # rank 0 tells the story; the others only what goes wrong
    try:
        return args.func(args)
    except CaseError as err:  # on every rank when the check is of identical input, or agreed on
        return _stop(rank, "error", err, 2)
    except RunFailure as failure:  # every rank stops at the same step (a reduction decides)
        return _stop(rank, "run stopped", str(failure).removeprefix("run stopped "), 3)
    except BrokenPipeError:
        # the reader went away (`fluidbed cases --keys | head`): say nothing more
        sys.stdout = open(os.devnull, "w")
        return 0
    except OSError as err:  # a folder or file the run cannot write or read
        _print_error("error", f"cannot write or read {err.filename or 'a file'}: {err.strerror or err}")
        _abort_other_ranks(4)
        return 4
    except BaseException:
        _abort_other_ranks(1, traceback=True)
        raise


def _stop(rank: int, kind: str, message, code: int) -> int:
    """One line from rank 0 when every rank stops on the error; when only this rank does (a
    check of its own share), this rank's line, then every rank is ended rather than left
    waiting."""
    from .parallel.ranks import all_stop_together

    if all_stop_together():
        if rank == 0:
            _print_error(kind, message)
        return code
    _print_error(kind, f"rank {rank}: {message}")
    _abort_other_ranks(code)
    return code


def _abort_other_ranks(code: int, traceback: bool = False) -> None:
    """A failure on one rank only (a file rank 0 cannot write, a fault): end every rank now
    rather than leave the others waiting in a collective call."""
    mpi = sys.modules.get("mpi4py.MPI")  # loaded only by a run on several ranks
    if mpi is None or mpi.COMM_WORLD.Get_size() == 1:
        return
    if traceback:
        import traceback as tb

        tb.print_exc()
    sys.stderr.flush()
    mpi.COMM_WORLD.Abort(code)


if __name__ == "__main__":
    sys.exit(main())
