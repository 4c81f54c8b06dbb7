"""The simulation: builds the core from a case, runs the time loop in chunks, writes the run
directory and calls hooks. The hot loop stays in C++; Python acts between chunks."""

from __future__ import annotations

import logging
import math
import time as wallclock
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import _core
from ..case import Case, CaseError
from ..case.resolve import default_gas_cfl_limit, particle_mass
from ..case.run_target import check_run_target
from ..errors import RunFailure
from ..io import CsvSeries, latest_valid_checkpoint, list_snapshots, write_checkpoint
from ..analysis.resume import load_hooks, save_hooks, state_path
from ..io.atomic import write_text_atomic
from ..io.checkpoints import ARRAYS as CHECKPOINT_ARRAYS, FRICTION_ARRAYS, ORDER_KEY, ROLLING_ARRAYS, checkpoint_name, read_checkpoint_share, write_checkpoint_ranks
from ..io.ranked_file import Share, remove_ranked
from ..io.diagnostics import COLUMNS, COUPLING_COLUMNS
from ..io.run_directory import check_run_directory, is_run, start_run_directory
from ..io.snapshots import snapshot_info, snapshot_name, write_snapshot, write_snapshot_ranks, write_xdmf
from ..parallel import Ranks, check_supported, decomposition_for, near_block, world
from ..parallel.fields import block_of
from .coupling import TwoWayCoupling
from .health import failure_message
from .initial import initial_particles
from .list_rebuilds import RebuildWatch
from .particles import ParticleArrays
from .preflight import preflight
from .progress import Progress
from .run_time import RunTime

log = logging.getLogger("fluidbed")


@dataclass(frozen=True)
class GridInfo:
    """The gas grid as hooks see it: 3-vectors, x vertical."""
    lo: tuple
    length: tuple
    cells: tuple
    periodic: tuple

    @property
    def spacing(self) -> tuple:
        return tuple(L / n for L, n in zip(self.length, self.cells))

    @classmethod
    def of(cls, case: Case) -> "GridInfo":
        return cls((0.0, 0.0, 0.0), tuple(case.box_length), tuple(case.cells), tuple(case.periodic))


def _make_core(case: Case, init: dict, decomposition=None, comm: int = 0):
    """The particle solver; with a decomposition, init holds this rank's particles with their
    global ids (init["id"]) and comm is the communicator's py2f()."""
    p, t, n = case.particles, case.time, case.numerics
    count = len(init["position"])
    radius = 0.5 * init["diameter"]
    mass = np.pi / 6.0 * p.density * init["diameter"] ** 3
    ids = init.get("id")
    return _core.DemSolver(
        lo=[0.0, 0.0, 0.0], length=case.box_length, periodic=case.periodic,
        gravity=[-case.physics.gravity, 0.0, 0.0], stiffness=p.stiffness, restitution=p.restitution,
        force_range=p.force_range, time_step=t.time_step, skin=n.neighbor_skin * p.diameter,
        integrator=t.integrator, sort_interval=n.sort_interval,
        position=np.ascontiguousarray(init["position"]), velocity=np.ascontiguousarray(init["velocity"]),
        radius=np.ascontiguousarray(radius), inverse_mass=np.ascontiguousarray(1.0 / mass),
        id=np.arange(count, dtype=np.int64) if ids is None else np.ascontiguousarray(ids, dtype=np.int64),
        max_overlap_ratio=n.max_overlap_ratio, decomposition=decomposition, comm=comm,
        friction=p.friction, wall_friction=p.wall_friction, tangential_stiffness=p.tangential_stiffness,
        tangential_restitution=p.tangential_restitution, rolling_friction=p.rolling_friction,
        wall_rolling_friction=p.wall_rolling_friction, rolling_damping=p.rolling_damping,
        contact_law=p.contact_law, young_modulus=p.young_modulus or 0.0, poisson_ratio=p.poisson_ratio)


def _owned_by(case: Case, decomposition, rank: int):
    """keep(position) -> mask of the centres the rank's block holds."""
    def keep(position):
        owner = _core.particle_owners(decomposition, [0.0, 0.0, 0.0], case.box_length, case.periodic,
                                      np.ascontiguousarray(position))
        return owner == rank
    return keep


# A frictional run's checkpoint also holds these per-particle arrays (storage order).


def _sorted_springs(springs: dict) -> dict:
    """Pair springs in the order one process writes them: by (lower id, higher id)."""
    if not springs:
        return {}
    ids = springs["pair_spring_ids"].reshape(-1, 2)
    order = np.lexsort((ids[:, 1], ids[:, 0]))
    return {name: value[order] for name, value in springs.items()}


def _rows(values, mine: np.ndarray) -> np.ndarray:
    """values[mine], without a copy when every row is mine (a restart reads only its own)."""
    values = np.asarray(values)
    return np.ascontiguousarray(values) if mine.all() else np.ascontiguousarray(values[mine])


def contact_duration(stiffness: float, reduced_mass: float, restitution: float) -> float:
    """Duration of a linear spring-dashpot contact: pi / sqrt(k/m - (eta / 2m)^2)."""
    log_e = math.log(restitution)
    eta = -2.0 * log_e * math.sqrt(reduced_mass * stiffness) / math.sqrt(math.pi**2 + log_e**2)
    return math.pi / math.sqrt(stiffness / reduced_mass - (eta / (2.0 * reduced_mass)) ** 2)


class Simulation:
    """A particle bed advancing in time.

    >>> sim = Simulation(Case.load("demo-2d"))
    >>> sim.run(steps=100)
    >>> sim.particles.position  # (n, 3) numpy view, x vertical
    """

    def __init__(self, case: Case | str | Path, run_dir: str | Path | None = None,
                 particles: dict | None = None, hooks=(), overwrite: bool = False):
        ranks = world()
        case = case if isinstance(case, Case) else Case.load(case)
        check_supported(case, ranks)
        run_dir = Path(run_dir) if run_dir is not None else None
        decomposition = decomposition_for(case, ranks) if ranks.several else None
        keep = _owned_by(case, decomposition, ranks.rank) if decomposition is not None else None
        init = initial_particles(case, particles, keep)
        shares = ranks.comm.allgather(len(init["position"])) if ranks.several else None
        total = ranks.total(len(init["position"]))
        # memory, before anything is allocated; a node that cannot hold its ranks stops them all
        ranks.all_or_none(lambda: preflight(case, total, ranks.size, shares, decomposition))
        old_files = ranks.on_root(lambda: check_run_directory(run_dir, overwrite)) if run_dir is not None else []
        self._build(case, run_dir, init, ranks, decomposition)
        if run_dir is not None and ranks.root:  # only now, when everything was accepted, is anything written
            start_run_directory(run_dir, old_files, case.name)
            write_text_atomic(run_dir / "case.toml", case.to_toml())
        self.hooks = list(hooks) + self._analysis_hooks()
        self._open_outputs()
        self._log_parameters()

    def _build(self, case: Case, run_dir: Path | None, init: dict, ranks: Ranks = Ranks(),
               decomposition=None) -> None:
        """The state both a new run and a restart start from (before their own outputs). On
        several ranks, init holds the particles of this rank's block with their global ids."""
        self.case = case
        self.ranks = ranks
        if case.numerics.threads > 0:
            _core.set_threads(case.numerics.threads)
        self.run_dir = run_dir
        self.decomposition = decomposition
        try:
            self._core = _make_core(case, init, decomposition, ranks.fortran_comm)
            self.coupling = TwoWayCoupling(case, self._core, decomposition, ranks) if case.gas.enabled else None
        except ValueError as err:  # a setting the core refuses (std::invalid_argument)
            raise CaseError(case.source, case.name, f"refused by the solver: {err}") from None
        self.particles = ParticleArrays(self._core)
        self.grid = GridInfo.of(case)
        self.hook_seconds: dict[str, float] = {}
        self._diag_parts = [{c: np.empty(0) for c in COLUMNS}]
        self._coupling_rows: dict[str, list] = {}
        self.cfl_exceeded_steps = 0
        self._snapshots: list[tuple] = []
        self._analysis: list = []
        self._chunk = 8
        self.stopped: str | None = None  # why the last run() stopped before its end (request_stop)
        self._stop_reason: str | None = None
        self._gas_cfl_warned = False
        self._overlap_warned = False

    @property
    def particle_count(self) -> int:
        """Particles of the whole run (all ranks)."""
        return self.ranks.total(self.particles.count)

    def _analysis_hooks(self, resumed: list | None = None) -> list:
        """The case's on-the-fly analyses (resumed: those of a checkpoint, on the process that
        runs them); self._analysis keeps them unwrapped, for the state saved with checkpoints."""
        a = self.case.analysis
        self._analysis = []
        if not a.enabled or self.run_dir is None:
            return []
        from ..analysis.hooks import spread_tracers, standard_hooks

        calls = (self.case.time.end_time - a.start_time) / (a.every_steps * self.case.time.time_step)
        hooks = resumed or standard_hooks(every_steps=a.every_steps, start_time=a.start_time,
                                          tracers_per_call=spread_tracers(calls))
        self._analysis = hooks  # on several ranks each rank holds its share (analysis/hooks.py)
        return hooks

    # state ---------------------------------------------------------------------------------
    @property
    def fields(self) -> dict | None:
        """Cell-centred gas fields (volume_fraction, velocity, pressure), None without gas."""
        if self.coupling is None:
            return None
        cached = getattr(self, "_fields_cache", None)
        if cached is None or cached[0] != self.step:
            self._fields_cache = (self.step, self.coupling.fields())
        return self._fields_cache[1]

    def _gathered_fields(self) -> dict | None:
        """The whole grid's fields on rank 0 (collective; this process's on one)."""
        if self.coupling is None or not self.ranks.several:
            return self.fields
        return self.coupling.gathered_fields()

    @property
    def time(self) -> float:
        return self._core.time

    @property
    def step(self) -> int:
        return self._core.step

    @property
    def time_step(self) -> float:
        return self._core.time_step

    @property
    def memory_bytes(self) -> int:
        return self._core.memory_bytes

    def kinetic_energy(self) -> float:
        return self._core.kinetic_energy()

    def add_hook(self, hook) -> None:
        if not (isinstance(getattr(hook, "every_steps", None), int) and hook.every_steps >= 1):
            raise CaseError("hook.every_steps", getattr(hook, "every_steps", None), "must be an integer >= 1")
        self.hooks.append(hook)

    # run directory -------------------------------------------------------------------------
    def _open_outputs(self) -> None:
        self._diag_file = None
        self._coupling_file = None
        if self.run_dir is None or not self.ranks.root:
            return
        handler = logging.FileHandler(self.run_dir / "log.txt")
        handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(message)s"))
        log.addHandler(handler)
        log.setLevel(logging.INFO)
        self._log_handler = handler
        self._diag_file = CsvSeries(self.run_dir / "diagnostics.csv", COLUMNS)
        if self.coupling is not None:
            self._coupling_file = CsvSeries(self.run_dir / "coupling.csv", COUPLING_COLUMNS)

    def _log_to_file(self, level: int, message: str) -> None:
        handler = getattr(self, "_log_handler", None)
        if handler is not None:
            handler.handle(log.makeRecord(log.name, level, __file__, 0, message, (), None))

    def _log_parameters(self) -> None:
        count = self.particle_count
        per_rank = self.ranks.comm.gather(self.particles.count, root=0) if self.ranks.several else None
        if not self.ranks.root:
            return
        c, p = self.case, self.case.particles
        sizes = c.sizes
        m_ab = 0.5 * particle_mass(sizes.smallest, p.density)  # the shortest contact: two of the smallest
        tc = contact_duration(p.stiffness, m_ab, p.restitution)
        log.info("case %s (%s): %d particles, box %s m, %s-D, integrator %s, %d threads",
                 c.name, c.source, count, [f"{x:.6g}" for x in c.box_length], c.dimension,
                 c.time.integrator, _core.max_threads())
        log.info("time step %.6g s (CFL_p limit %g at %g m/s); stiffness k = %.6g N/m, tau_col = %.6g s = %.3g dt "
                 "(Eq. 21); contact lasts %.3g steps; e = %g, force range %.3g d_p",
                 self.time_step, c.time.particle_cfl, c.time.velocity_scale, p.stiffness, c.collision_time,
                 c.collision_time / self.time_step, tc / self.time_step, p.restitution, p.force_range / p.diameter)
        if sizes.largest > sizes.smallest:
            drag = "; the drag takes Beetstra's polydisperse form" if c.gas.enabled and c.gas.drag_law == "beetstra" else ""
            log.info("sizes %.4g to %.4g m (%s), Sauter mean d_32 = %.4g m (the d_p above); tau_col and the contact "
                     "are the smallest pair's%s", sizes.smallest, sizes.largest, c.particles.size_distribution.kind,
                     p.diameter, drag)
        if self._core.frictional:
            log.info("friction mu = %g (walls %g), tangential k_t = %.6g N/m, e_t = %g; rolling resistance mu_r = %g "
                     "(walls %g); the particles rotate", p.friction, p.wall_friction, p.tangential_stiffness,
                     p.tangential_restitution, p.rolling_friction, p.wall_rolling_friction)
        self._log_gas_step(c)
        log.info("memory %.1f bytes per particle", self.memory_bytes / max(1, self.particles.count))
        if per_rank is not None:
            self._log_decomposition(per_rank)
        elif c.numerics.decomposition is not None:
            log.info("numerics.decomposition = %s applies under mpirun; this run is one process",
                     list(c.numerics.decomposition))

    @staticmethod
    def _log_gas_step(c) -> None:
        """The gas step's sub-iterations and CFL limit, with a warning when the limit lies
        beyond the range the sub-iterations hold stable (docs/gas.md)."""
        if not c.gas.enabled:
            return
        stable = default_gas_cfl_limit(c.gas.sub_iterations, c.dimension)
        log.info("gas step: %d particle steps, %d sub-iterations, gas CFL held below %s", c.time.particle_substeps,
                 c.gas.sub_iterations, f"{c.time.gas_cfl_limit:.3g}" if c.time.gas_cfl_limit > 0 else "nothing (fixed)")
        if c.time.gas_cfl_limit > stable:
            log.warning("time.gas_cfl_limit = %g is above the %.2g that gas.sub_iterations = %d hold stable "
                        "(docs/gas.md)%s", c.time.gas_cfl_limit, stable, c.gas.sub_iterations,
                        ": raise gas.sub_iterations to 3" if c.gas.sub_iterations <= 2 else "")

    def _log_decomposition(self, per_rank: list) -> None:
        dim, dec = self.case.dimension, self.decomposition
        cells = [int(np.prod([r[1] - r[0] for r in dec.cell_range(rank)][:dim])) for rank in range(self.ranks.size)]
        log.info("%d ranks, blocks %s (%s); particles per rank %s, cells per rank %s", self.ranks.size,
                 " x ".join(str(b) for b in list(dec.blocks)[:dim]),
                 "numerics.decomposition" if self.case.numerics.decomposition else "lateral cuts, fewest seam faces",
                 per_rank, cells)

    # outputs -------------------------------------------------------------------------------
    def _particle_record(self) -> dict:
        return {name: make() for name, make in self._particle_record_makers().items()}

    def _particle_record_makers(self) -> dict:
        """A function per snapshot array that makes it when called (several ranks write one at
        a time, so that the copies never exist all at once)."""
        P = self.particles
        made = {"position": self.wrapped_position, "velocity": lambda: np.array(P.velocity),
                "diameter": lambda: P.diameter, "id": lambda: np.array(P.id)}
        if self._core.frictional:
            made["angular_velocity"] = lambda: np.array(P.angular_velocity)
        return made

    def wrapped_position(self) -> np.ndarray:
        """A copy of the particle centres folded into the box. The core wraps positions only
        when it rebuilds its neighbour lists, so between rebuilds a centre may lie up to half
        the neighbour skin beyond a periodic side; snapshots store this folded copy."""
        position = np.array(self.particles.position)
        for axis, periodic in enumerate(self.grid.periodic):
            if periodic:
                lo, length = self.grid.lo[axis], self.grid.length[axis]
                position[:, axis] = lo + np.mod(position[:, axis] - lo, length)
        return position

    def grid_info(self) -> dict:
        return {"lo": list(self.grid.lo), "length": list(self.grid.length), "cells": list(self.grid.cells)}

    def write_snapshot(self) -> Path | None:
        """The snapshot of this step (on several ranks: each rank writes its particles and its
        block of the gas fields, and rank 0 the index that joins them; every rank must call it)."""
        if self.run_dir is None:
            return None
        name = snapshot_name(self.step)
        path = self.run_dir / "snapshots" / name
        fields = self.fields or {}
        header = dict(time=self.time, step=self.step, case_toml=self.case.to_toml(), grid=self.grid_info())
        if self.ranks.several:
            first = self.coupling.gas.block_first_cell if fields else (0, 0, 0)
            count = write_snapshot_ranks(self.ranks, path, particles=self._particle_record_makers(), fields=fields,
                                         first_cell=first, **header)
        else:
            count = self.particles.count
            write_snapshot(path, particles=self._particle_record(), fields=fields, **header)
        if not self.ranks.root:
            return None
        entry = (name, self.time, count, self.grid_info(), sorted(fields))
        self._snapshots = [e for e in self._snapshots if e[0] != name] + [entry]
        write_xdmf(self.run_dir, self._snapshots, ("angular_velocity",) if self._core.frictional else ())
        return self.run_dir / "snapshots" / name

    def state(self) -> dict | None:
        """Everything a restart needs (on several ranks: gathered to rank 0, None elsewhere;
        every rank must call it)."""
        gas = self.coupling.state() if self.coupling is not None else None  # collective
        if self.ranks.several:  # rows in the common storage order, as one process stores them
            springs = self._own_pair_springs() if self._core.frictional else {}
            gathered = {name: self.ranks.comm.gather(value, root=0) for name, value in springs.items()}
            state = self.ranks.gather_rows(self._own_rows(), by=ORDER_KEY)
            if state is None:
                return None
            del state[ORDER_KEY]
            state.update(_sorted_springs({name: np.concatenate(parts) for name, parts in gathered.items()}))
        else:
            state = {name: np.array(getattr(self._core, name)) for name in CHECKPOINT_ARRAYS}
            state.update(self._friction_state())
        state.update(self._scalars())
        if gas is not None:
            state.update(gas)
        return state

    def _own_rows(self, lazy: bool = False) -> dict:
        """This rank's particles (no ghosts) with their keys of the common storage order, and a
        frictional run's spins, torques and wall springs; lazy: a function per array that
        copies it when called (a checkpoint writes one at a time)."""
        own = self._core.ghost == 0

        def rows(name):
            return lambda: np.asarray(getattr(self._core, name))[own]
        made = {name: rows(name) for name in (*CHECKPOINT_ARRAYS, *self._friction_rows(), ORDER_KEY)}
        return made if lazy else {name: make() for name, make in made.items()}

    def _friction_rows(self) -> tuple:
        """The per-particle arrays of a frictional run's checkpoint (none without friction)."""
        if not self._core.frictional:
            return ()
        return (*FRICTION_ARRAYS, *ROLLING_ARRAYS) if self._core.rolling else FRICTION_ARRAYS

    def _own_pair_springs(self) -> dict:
        """The pair springs in contact that this rank keeps in a checkpoint: those whose lower
        id it owns (a pair across a seam is held by both ranks, alike)."""
        ids, shear, roll = self._core.pair_springs()
        ids, shear, roll = np.asarray(ids).reshape(-1, 2), np.asarray(shear).reshape(-1, 3), np.asarray(roll).reshape(-1, 3)
        if self.ranks.several:
            mine = np.isin(ids[:, 0], np.asarray(self._core.id)[self._core.ghost == 0])
            ids, shear, roll = ids[mine], shear[mine], roll[mine]
        out = {"pair_spring_ids": ids, "pair_springs": shear}
        if self._core.rolling:
            out["pair_rolls"] = roll
        return out

    def _pair_spring_blocks(self) -> dict:
        """This rank's pair springs as blocks of the checkpoint's whole arrays (collective)."""
        if not self._core.frictional:
            return {}
        springs = self._own_pair_springs()
        counts = self.ranks.comm.allgather(len(springs["pair_spring_ids"]))
        first, total = sum(counts[:self.ranks.rank]), sum(counts)
        return {name: Share(value, start=(first, 0), whole=(total, value.shape[1])) for name, value in springs.items()}

    def _friction_state(self) -> dict:
        """Frictional runs (one process): the spins, the last torques (velocity Verlet's next
        half kick), and the tangential springs of the walls (per particle) and of the pairs in
        contact (by the pair's ids)."""
        core = self._core
        if not core.frictional:
            return {}
        state = {name: np.array(getattr(core, name)) for name in self._friction_rows()}
        state.update(self._own_pair_springs())
        return state

    def _load_friction_state(self, state: dict, mine: np.ndarray | None = None) -> None:
        """A frictional run's spins and springs; on several ranks, the rows `mine` of the
        state's and the pair springs of the particles this rank now holds."""
        core = self._core
        if not core.frictional:
            return
        missing = [k for k in (*FRICTION_ARRAYS, "pair_spring_ids", "pair_springs") if k not in state]
        if missing:  # a frictionless run continued with friction
            if self.ranks.root:
                log.warning("the checkpoint holds no spins or tangential springs (a frictionless run): "
                            "the particles start without spin and every contact unstretched")
            return
        rows = (lambda name: state[name]) if mine is None else (lambda name: _rows(state[name], mine))
        for name in FRICTION_ARRAYS:
            getattr(core, name)[...] = rows(name)
        ids = np.ascontiguousarray(state["pair_spring_ids"][...], dtype=np.int64).reshape(-1, 2)
        shear = np.ascontiguousarray(state["pair_springs"][...], dtype=float).reshape(-1, 3)
        roll = np.zeros_like(shear)
        if core.rolling and "wall_roll" in state:
            core.wall_roll[...] = rows("wall_roll")
            roll = np.ascontiguousarray(state["pair_rolls"][...], dtype=float).reshape(-1, 3)
        elif core.rolling and self.ranks.root:
            log.warning("the checkpoint holds no rolling springs: every contact's starts unstretched")
        if mine is not None:  # the pairs of this rank's particles (their partners' ranks keep theirs)
            held = np.isin(ids, np.asarray(core.id)).any(axis=1)
            ids, shear, roll = ids[held], shear[held], roll[held]
        core.load_pair_springs(ids, np.ascontiguousarray(shear), np.ascontiguousarray(roll))

    def _scalars(self) -> dict:
        core = self._core
        return dict(time=core.time, step=core.step, displacement_bound=core.displacement_bound,
                    steps_since_sort=core.steps_since_sort, list_frame_velocity=np.array(core.list_frame_velocity))

    def write_checkpoint(self, analysis: bool = True) -> Path | None:
        """The checkpoint of this step (on several ranks: each rank writes its particles and
        its gas blocks, rank 0 the index that joins them; every rank must call it), and the
        analyses' state beside it (analysis=False: the caller saves it after the hooks due at
        this step)."""
        if self.run_dir is None:
            return None
        path = self.run_dir / "checkpoints" / checkpoint_name(self.step)
        if self.ranks.several:
            blocks, values = self.coupling.state_blocks() if self.coupling is not None else ({}, {})
            blocks = {**blocks, **self._pair_spring_blocks()}
            write_checkpoint_ranks(self.ranks, path, self._own_rows(lazy=True), blocks, {**self._scalars(), **values},
                                   self.case.to_toml())
        else:
            write_checkpoint(path, self.state(), self.case.to_toml())
        if analysis:
            self._save_analysis()
        if self.ranks.root:
            log.info("checkpoint %s at t = %.6g s", path.name, self.time)
        return path if self.ranks.root else None

    def _load_state(self, state: dict, mine: np.ndarray | None = None) -> None:
        """Overwrite the core's state; on several ranks, with the checkpoint's rows `mine`."""
        core = self._core
        names = CHECKPOINT_ARRAYS
        if mine is not None:
            # this rank's rows with their keys of the common storage order (the last sort's)
            rows = {name: _rows(state[name], mine) for name in (*names, ORDER_KEY)}
            core.release_particles()
            core.load_particles(**rows)
            del rows
            self.particles = ParticleArrays(core)
            self._load_friction_state(state, mine)
        else:
            if len(state["id"]) != core.count:
                raise ValueError("checkpoint particle count differs from the case")
            for name in names:
                getattr(core, name)[...] = state[name]
            self._load_friction_state(state)
        core.step = int(state["step"])
        core.time = float(state["time"])
        core.displacement_bound = float(state["displacement_bound"])
        core.steps_since_sort = int(state["steps_since_sort"])
        # older checkpoints lack the frame: a resting one is as valid, only rebuilds may shift
        core.list_frame_velocity = tuple(float(v) for v in state.get("list_frame_velocity", (0.0, 0.0, 0.0)))
        core.refresh()
        if self.coupling is not None:
            self.coupling.load_state(state)

    @classmethod
    def restart(cls, run_dir: str | Path, overrides=(), hooks=()) -> "Simulation":
        """Continue the run in run_dir from its latest checkpoint (bit-for-bit)."""
        ranks = world()
        run_dir = Path(run_dir)
        # several ranks: rank 0 checks the files' structure, and each rank then reads its rows
        found = ranks.on_root(lambda: latest_valid_checkpoint(run_dir, read_arrays=not ranks.several))
        if found is None:
            raise CaseError("--restart", str(run_dir),
                            "must be a run directory holding a readable checkpoints/checkpoint_*.h5"
                            + ("" if run_dir.is_dir() else " (no such folder)"))
        path, state, case_toml, passed_over = found
        if ranks.root:
            for why in passed_over:
                log.warning("skipping a checkpoint that cannot be restarted from (the file is kept): %s", why)
        case = Case.from_dict(tomllib.loads(case_toml), f"checkpoint {path}")
        case = _with_restart_overrides(case, overrides) if overrides else case
        check_supported(case, ranks)
        sim = cls.__new__(cls)
        sim.ranks = ranks
        if ranks.several:
            decomposition = decomposition_for(case, ranks)
            state, count = ranks.all_or_none(
                lambda: read_checkpoint_share(path, near_block(case, decomposition, ranks.rank),
                                              _owned_by(case, decomposition, ranks.rank)))
        else:
            decomposition, count = None, len(state["id"])
        sim._init_restart(case, run_dir, state, hooks, decomposition, count)
        if ranks.root:
            log.info("restarted from %s at t = %.6g s (step %d)", path.name, sim.time, sim.step)
        return sim

    def _init_restart(self, case, run_dir, state, hooks, decomposition, count: int) -> None:
        """state: the whole checkpoint (one process) or this rank's share of it (several)."""
        init = {"position": state["position"], "velocity": state["velocity"], "diameter": 2.0 * state["radius"],
                "id": state["id"]}
        mine = None
        if self.ranks.several:
            mine = _owned_by(case, decomposition, self.ranks.rank)(init["position"])
            init = {k: _rows(v, mine) for k, v in init.items()}
        shares = self.ranks.comm.allgather(len(init["position"])) if self.ranks.several else None
        self.ranks.all_or_none(lambda: preflight(case, count, self.ranks.size, shares, decomposition))
        self._build(case, run_dir, init, self.ranks, decomposition)
        self._load_state(state, mine)
        self.hooks = list(hooks) + self._analysis_hooks(self._resumed_analysis())
        if self.ranks.root and not is_run(run_dir):  # a run written before the marker existed
            start_run_directory(run_dir, [], case.name)
        self._open_outputs()
        for series in (self._diag_file, self._coupling_file):
            if series is not None and series.truncate_after(self.step):
                log.info("%s: kept the complete rows up to step %d", series.path.name, self.step)
        if self.ranks.root:
            self._resume_snapshots(run_dir)
        self._log_parameters()

    def _analysis_settings(self) -> dict:
        return dict(self.case.analysis)

    def _resumed_analysis(self) -> list | None:
        """The analyses as the checkpoint left them, this rank's share of them, or None: they
        then start afresh, and the log says why. Collective."""
        if not self.case.analysis.enabled:
            return None
        loaded = (load_hooks(state_path(self.run_dir, self.step), self._analysis_settings())
                  if self.ranks.root else None)
        fields = {}
        if self.ranks.several:  # every rank the hooks, but only its blocks of the kept fields
            if self.ranks.root and loaded[0] is not None:
                light = [getattr(hook, "without_fields", lambda: (hook, None))() for hook in loaded[0]]
                loaded = ([hook for hook, _ in light], loaded[1])
                fields = {i: kept for i, (_, kept) in enumerate(light) if kept is not None}
            loaded = self.ranks.comm.bcast(loaded, root=0)
            fields = self._scatter_blocks(fields)
        hooks, why = loaded
        if hooks is None:
            if self.ranks.root:
                log.warning("on-the-fly analyses start afresh at step %d: %s", self.step, why)
            return None
        if self.ranks.root:
            log.info("on-the-fly analyses resumed as they were at step %d", self.step)
        hooks = [hook.localized(self) for hook in hooks]
        for i, blocks in fields.items():
            hooks[i].with_fields(*blocks)
        return hooks

    def _scatter_blocks(self, whole: dict) -> dict:
        """Rank 0's whole-grid fields (key -> tuple of arrays or None) as each rank's blocks."""
        parts = None
        if self.ranks.root:
            parts = [{k: tuple(None if a is None else block_of(a, self.decomposition, r) for a in arrays)
                      for k, arrays in whole.items()} for r in range(self.ranks.size)]
        return self.ranks.comm.scatter(parts, root=0)

    def _save_analysis(self) -> None:
        """The analyses' state beside this step's checkpoint, as the hooks are now (after
        their calls at this step: the time loop saves it once they have run), in the form one
        process holds them (gathered onto rank 0: collective)."""
        if not self._analysis or self.run_dir is None:
            return
        whole = [hook.gathered(self) for hook in self._analysis]
        if self.ranks.root:
            save_hooks(state_path(self.run_dir, self.step), whole, self._analysis_settings())

    def _resume_snapshots(self, run_dir: Path) -> None:
        """List the snapshots up to the restart step; later ones are removed, since the run
        writes them again, bit for bit; unreadable ones are kept and left out of the list."""
        later = 0
        for snap in list_snapshots(run_dir):
            try:
                info = snapshot_info(snap)
            except (OSError, KeyError, ValueError) as err:
                log.warning("snapshot %s cannot be read and is left out of snapshots.xdmf (%s)", snap, err)
                continue
            if info["step"] > self.step:
                remove_ranked(snap)
                later += 1
            else:
                self._snapshots.append((snap.name, info["time"], info["count"], info["grid"], info["fields"]))
        if later:
            log.info("removed %d snapshots after step %d: the continued run writes them again", later, self.step)

    # time loop -----------------------------------------------------------------------------
    @property
    def step_unit(self) -> int:
        """Particle steps per call of the core now: 1, or the particle steps per gas step with a
        gas phase (time.particle_substeps, fewer while the gas CFL is held: gas_step.py)."""
        return self.coupling.substeps if self.coupling is not None else 1

    def _round_up(self, steps: int, unit: int | None = None) -> int:
        unit = self.step_unit if unit is None else unit
        return -(-steps // unit) * unit

    @property
    def _event_unit(self) -> int:
        """The case's gas step in particle steps: targets and output intervals are whole ones,
        whatever the gas step now, so that they do not depend on its history."""
        return self.case.time.particle_substeps if self.coupling is not None else 1

    def _target_step(self, end_time, steps) -> int:
        check_run_target(end_time, steps)
        if steps is not None:
            rounded = self._round_up(int(steps), self._event_unit)
            if rounded != steps:
                log.info("running %d particle steps instead of %d: a gas step takes %d particle steps",
                         rounded, steps, self._event_unit)
            return self.step + rounded
        end_time = self.case.time.end_time if end_time is None else end_time
        return max(self.step, self._round_up(math.ceil(end_time / self.time_step - 1e-9), self._event_unit))

    def _interval_steps(self, seconds: float) -> int | None:
        """An output interval in particle steps, in whole gas steps of the case's size (a gas
        step cut to hold the CFL ends at the first gas step at or after it)."""
        return self._round_up(max(1, round(seconds / self.time_step)), self._event_unit) if seconds > 0 else None

    def _periods(self) -> list[int]:
        out = self.case.output
        return [k for k in (self._interval_steps(out.snapshot_interval), self._interval_steps(out.checkpoint_interval),
                            *[h.every_steps for h in self.hooks]) if k]

    def _next_event(self, target: int) -> int:
        return min([target] + [(self.step // k + 1) * k for k in self._periods()])

    @property
    def diagnostics(self) -> dict[str, np.ndarray]:
        """Per-step records (every output.diagnostics_interval steps): step, time, kinetic_energy,
        max_overlap_ratio, max_cfl."""
        if len(self._diag_parts) > 1:
            self._diag_parts = [{k: np.concatenate([p[k] for p in self._diag_parts]) for k in COLUMNS}]
        return self._diag_parts[0]

    @property
    def coupling_diagnostics(self) -> dict[str, np.ndarray]:
        """Per gas step: step, time, pressure_drop, bed_weight, bed_height, bed_volume_fraction,
        gas_kinetic_energy, particle_kinetic_energy, exchange_x/y/z, floor_hits."""
        return {k: np.array(v) for k, v in self._coupling_rows.items()}

    def _advance(self, steps: int) -> None:
        if self.coupling is None:
            t0 = wallclock.perf_counter()
            self._core.advance(steps)
            self._advance_seconds = getattr(self, "_advance_seconds", 0.0) + wallclock.perf_counter() - t0
            self._collect(self._core.step_diagnostics())
            self._check_health(self._core.health)
            return
        # whole gas steps in C++, each recorded: the last may end beyond `steps`
        t0 = wallclock.perf_counter()
        self.coupling.advance(steps)
        self._advance_seconds = getattr(self, "_advance_seconds", 0.0) + wallclock.perf_counter() - t0
        self._collect(self._core.step_diagnostics())
        self._collect_coupling(self.coupling.take_records())  # the gas steps before a failed one
        self._check_health(self.coupling.health)

    def _log_gas_step_changes(self, rows: dict) -> None:
        """The gas-step control's decisions (time.gas_cfl_limit, cpp/solver/gas_step_control.hpp)."""
        if not self.ranks.root:
            return
        for time, cfl, before, after in zip(rows["time"], rows["gas_cfl"], rows["substeps"], rows["next_substeps"]):
            if after != before:
                why = (f"gas CFL {cfl:.3g} above time.gas_cfl_limit = {self.case.time.gas_cfl_limit:g}"
                       if after < before else "the gas slower again")
                log.info("t = %.6g s: %s: %d particle steps per gas step (were %d)", time, why, after, before)

    def _check_health(self, health: tuple) -> None:
        """Stop with one line that names what went wrong (cpp/core/health.hpp); the outputs
        written so far, checkpoints included, stay as they were."""
        issue, step, value = health
        if issue != "none":
            raise RunFailure(failure_message(self, issue, step, value))

    def _collect(self, rec: dict) -> None:
        n = len(rec["time"])
        steps = np.arange(self.step - n + 1, self.step + 1)
        keep = steps % self.case.output.diagnostics_interval == 0
        rows = {"step": steps[keep], **{k: rec[k][keep] for k in COLUMNS[1:]}}
        self._diag_parts.append(rows)
        if self._diag_file is not None:
            self._diag_file.append(rows)
        exceeded = int(np.count_nonzero(rec["max_cfl"] > self.case.time.particle_cfl))
        if exceeded and self.cfl_exceeded_steps == 0 and self.ranks.root:
            log.warning("CFL_p = %.3g exceeds the limit %g at t = %.6g s (Eq. 20): reduce time.time_step (in a case "
                        "file that leaves it to its default: raise time.velocity_scale = %g m/s)",
                        rec["max_cfl"].max(), self.case.time.particle_cfl, self.time, self.case.time.velocity_scale)
        self.cfl_exceeded_steps += exceeded
        self._warn_of_large_overlaps(rec)
        self._watch_list_rebuilds(n, rec)

    def _watch_list_rebuilds(self, steps: int, rec: dict) -> None:
        """Warn once when the neighbour list is rebuilt on most steps (list_rebuilds.py)."""
        builds = getattr(self._core, "list_builds", None)
        if builds is None or not steps or not self.ranks.root:
            return
        watch = getattr(self, "_rebuilds", None)
        if watch is None:  # the first chunk of a run or of a restart: count from here
            self._rebuilds = RebuildWatch(self.case.numerics.neighbor_skin, builds)
            return
        watch.update(steps, builds, float(np.max(rec["max_cfl"])), self.time)

    def _warn_of_large_overlaps(self, rec: dict) -> None:
        """Once per run, when a compression passes half of where the health check stops the run:
        the springs are too soft for the impacts, which a user can still fix from a checkpoint."""
        limit = self.case.numerics.max_overlap_ratio
        if self._overlap_warned or not len(rec["max_overlap_ratio"]) or not self.ranks.root:
            return
        largest = float(np.max(rec["max_overlap_ratio"]))
        if largest > 0.5 * limit:
            self._overlap_warned = True
            log.warning("a contact compressed by %.3g of its contact diameter at t = %.6g s, over half of "
                        "numerics.max_overlap_ratio = %g where the run stops: the springs are soft for these impacts. "
                        "Raise particles.stiffness (now %.4g N/m) with a time.time_step (now %.4g s) that resolves it "
                        "(Eq. 21); a case file that leaves both to their defaults does this through time.velocity_scale "
                        "(now %g m/s); a restart keeps the run's values unless they are set",
                        largest, self.time, limit, self.case.particles.stiffness, self.case.time.time_step,
                        self.case.time.velocity_scale)

    def coupling_diagnostics_now(self) -> dict:
        """The coupled diagnostics of the current state (one row), without advancing."""
        return {k: v[0] for k, v in self._coupling_columns(self.coupling.measure()).items()}

    def _collect_coupling(self, records: dict) -> None:
        if not records["step"]:
            return
        self._log_gas_step_changes(records)
        self._warn_gas_cfl(records)
        columns = self._coupling_columns(records)
        for k, v in columns.items():
            self._coupling_rows.setdefault(k, []).extend(v)
        if self._coupling_file is not None:
            self._coupling_file.append({k: np.asarray(v) for k, v in columns.items()})

    def _coupling_columns(self, records: dict) -> dict:
        """coupling.csv's columns from the core's records (cpp/solver/coupled_record.hpp)."""
        case = self.case
        area = case.box_length[1] * case.box_length[2]
        weight = (case.particles.density - case.gas.density) * case.physics.gravity / area
        return {k: [weight * v for v in records["solid_volume"]] if k == "bed_weight" else records[k]
                for k in COUPLING_COLUMNS}

    def _warn_gas_cfl(self, records: dict) -> None:
        """Once, at the first gas step whose CFL (max over cells and directions of |u_g|
        dt_gas / dx of the cell-centred interstitial gas velocity, all ranks) exceeds the range
        its sub-iterations keep stable (case.resolve.default_gas_cfl_limit) where the control
        cannot cut the gas step further (one particle step per gas step, or the control off)."""
        if self._gas_cfl_warned:
            return
        stable = default_gas_cfl_limit(self.case.gas.sub_iterations, self.case.domain.dimension)
        control = self.case.time.gas_cfl_limit > 0
        for time, cfl, substeps in zip(records["time"], records["gas_cfl"], records["substeps"]):
            if cfl > stable and (substeps == 1 or not control):
                self._gas_cfl_warned = True
                if self.ranks.root:
                    log.warning("gas CFL = %.3g at t = %.6g s, at %d particle steps per gas step, exceeds the %g "
                                "that gas.sub_iterations = %d hold stable (docs/gas.md): %s", cfl, time, substeps,
                                stable, self.case.gas.sub_iterations, self._gas_cfl_remedy())
                return

    def _gas_cfl_remedy(self) -> str:
        t = self.case.time
        remedies = []
        if t.gas_cfl_limit <= 0:
            remedies.append(f"lower time.particle_substeps (now {t.particle_substeps}) or set time.gas_cfl_limit "
                            "(now 0: the gas step is fixed)")
        if self.case.gas.sub_iterations <= 2:
            remedies.append(f"raise gas.sub_iterations to 3 (stable to "
                            f"{default_gas_cfl_limit(3, self.case.domain.dimension):.2g})")
        remedies.append("lower time.time_step")
        return ", or ".join(remedies)

    def _events(self, previous: int, target: int) -> None:
        def due(k):
            return k and self.step // k > previous // k

        out = self.case.output
        # the end's own snapshot and checkpoint are the finish's (a cut gas step may end beyond it)
        if due(self._interval_steps(out.snapshot_interval)) and self.step < target:
            self.write_snapshot()
        checkpoint = due(self._interval_steps(out.checkpoint_interval)) and self.step < target
        if checkpoint:
            self.write_checkpoint(analysis=False)
        for hook in self.hooks:
            if due(hook.every_steps):
                t0 = wallclock.perf_counter()
                hook(self)
                key = type(getattr(hook, "hook", hook)).__name__
                self.hook_seconds[key] = self.hook_seconds.get(key, 0.0) + wallclock.perf_counter() - t0
        if checkpoint:
            self._save_analysis()  # now that the hooks due at this step have run

    def run(self, end_time: float | None = None, steps: int | None = None, progress: bool = True) -> None:
        """Advance to end_time (default: the case's) or by a number of steps (rounded up to
        whole gas steps when the gas phase is on)."""
        target = self._target_step(end_time, steps)
        self._run_time = RunTime(self)
        bar = Progress(self.step, target, self.time_step, self.particle_count,
                       interval=self.case.output.progress_interval, enabled=progress and self.ranks.root)
        for hook in self.hooks:
            getattr(hook, "start", lambda sim: None)(self)
        # a new run's first snapshot (rank 0 knows the snapshots a restart found)
        if self.run_dir is not None and self.ranks.on_root(lambda: not self._snapshots):
            self.write_snapshot()
        self.stopped = None
        try:
            while self.step < target:
                # whole gas steps until at least `chunk` particle steps: the chunk (chosen by the
                # clock) never reaches past the next event, so events fall at the first gas step
                # that ends at or after them, however the run is chunked
                chunk = min(self._next_event(target) - self.step, self._chunk)
                previous = self.step
                t0 = wallclock.perf_counter()
                self._advance(chunk)
                self._adapt_chunk(chunk, wallclock.perf_counter() - t0)
                self._events(previous, target)
                bar.update(self.step)
                if self._stop_agreed():
                    self.stopped = self._stop_reason or "a stop requested on another rank"
                    self._stop_reason = None  # a later run() runs
                    if self.ranks.root:
                        log.warning("stopping at step %d (t = %.6g s) on %s: writing a checkpoint to continue from",
                                    self.step, self.time, self.stopped)
                    break
        except RunFailure as failure:
            bar.close(self.step)
            self._log_to_file(logging.ERROR, str(failure))  # the caller shows it to the user
            raise
        bar.close(self.step)
        self._finish()

    def request_stop(self, reason: str = "request") -> None:
        """Stop the run at the end of the current chunk of steps (a whole gas step), with the
        snapshot and the checkpoint a finished run writes; safe to call from a signal handler.
        run() then returns with sim.stopped set to the reason."""
        self._stop_reason = reason

    @property
    def stop_requested(self) -> bool:
        """Whether request_stop was called on this process and the run has not stopped yet."""
        return self._stop_reason is not None

    def _stop_agreed(self) -> bool:
        """Whether any rank was asked to stop (all then stop after the same chunk)."""
        return self.ranks.any(self.stop_requested)

    def _adapt_chunk(self, chunk: int, seconds: float) -> None:
        """Aim at about 0.2 s per core call: long enough to amortise Python, short for progress.
        On several ranks rank 0's choice holds for all: a core call ends with a collective sum,
        so ranks whose clocks chose different chunks would pair unlike collectives and hang."""
        if chunk >= self._chunk:
            rate = chunk / max(seconds, 1e-9)
            self._chunk = int(min(max(1, 0.2 * rate), 4 * self._chunk, 100_000))
        if self.ranks.several:
            self._chunk = self.ranks.comm.bcast(self._chunk, root=0)

    def _log_rank_balance(self) -> None:
        """Which rank is slow: each rank's time stepping, less its exchanges and its waits in the
        step's reductions (where the others wait for the slowest)."""
        t = self._core.exchange_traffic
        total = getattr(self, "_advance_seconds", 0.0)
        mine = (self.particles.count, self._core.count - self.particles.count, total - t["seconds"] - t["reduction_seconds"],
                t["seconds"], t["reduction_seconds"])
        rows = self.ranks.comm.gather(mine, root=0)
        if not self.ranks.root:
            return
        slowest = max(range(len(rows)), key=lambda r: rows[r][2])
        for r, (own, ghosts, busy, exchange, waiting) in enumerate(rows):
            log.info("rank %d: %d particles + %d ghosts, computing %.3g s%s, exchanging particles %.3g s, "
                     "waiting %.3g s%s", r, own, ghosts, busy, " (gas included)" if self.coupling else "",
                     exchange, waiting, "  (slowest)" if r == slowest else "")

    def _finish(self) -> None:
        for hook in self.hooks:
            getattr(hook, "finish", lambda sim: None)(self)
        if self.run_dir is not None:
            self.write_snapshot()
            self.write_checkpoint()
        if self.ranks.several:
            self._log_rank_balance()
        if not self.ranks.root:
            return
        if self.cfl_exceeded_steps:
            log.warning("CFL_p exceeded its limit on %d steps", self.cfl_exceeded_steps)
        for name, seconds in self.hook_seconds.items():
            log.info("hook %s took %.3g s", name, seconds)
        if getattr(self, "_run_time", None) is not None:
            log.info("%s", self._run_time.summary(self))
        if len(self.diagnostics["time"]):
            log.info("t = %.6g s: kinetic energy %.6g J, max overlap %.4g d_p, max CFL_p %.4g",
                     self.time, self.diagnostics["kinetic_energy"][-1],
                     self.diagnostics["max_overlap_ratio"].max(), self.diagnostics["max_cfl"].max())

    def close(self) -> None:
        handler = getattr(self, "_log_handler", None)
        if handler is not None:
            log.removeHandler(handler)
            handler.close()
            self._log_handler = None


def _with_restart_overrides(case, overrides):
    """The run's case with a restart's overrides. The time step must stay the run's: a restart
    goes on counting the checkpoint's steps, and the time of a step is step * dt, so another dt
    would re-date the run (its time, its end and every interval)."""
    changed = case.with_overrides(overrides)
    before, after = case.time.time_step, changed.time.time_step
    if not math.isclose(before, after, rel_tol=1e-12, abs_tol=0.0):
        raise CaseError("time.time_step", after, f"a restart keeps the run's own time step ({before!r} s), since "
                        "the time of a step is step x dt. To go on with another time step, start "
                        "a new run from a snapshot (particles.initial.kind = 'file'); to stiffen the contacts, "
                        "particles.stiffness may change on restart, up to tau_col = 3 dt (Eq. 21)")
    return changed
