"""The analyses as simulation hooks (protocol in ``fluidbed.simulation.hooks``).

Each hook runs every ``every_steps`` steps, reads ``sim.time``, ``sim.particles``,
``sim.fields`` and ``sim.grid``, and writes its results into ``sim.run_dir/analysis/``
(see ``storage``) every ``write_every`` calls and at ``finish``. A hook that needs the gas
fields does nothing while ``sim.fields`` is None (particle-only runs).

On several ranks every rank calls each hook with its own particles and its block of the grid
(``fluidbed.parallel.block_view``): sums and the bed height are reduced onto rank 0, tracers
move with the blocks they are in, the gas fraction is gathered whole only for bubble
labelling, and rank 0 holds the results and writes them. ``gathered`` and ``localized`` turn a
hook into its one-process form for a checkpoint and back into a rank's share at a restart, on
any rank count.
"""

from __future__ import annotations

import copy

import numpy as np

from . import storage
from .bed_height import DEFAULT_FRACTION, BedHeightSeries
from .bubbles import DEFAULT_CUTOFF, identify_bubbles
from .grid import Grid
from .residence_time import DEFAULT_MAX_TRACERS, TracerCloud
from .statistics import (DEFAULT_HIGH_THRESHOLD, DEFAULT_LOW_THRESHOLD, GasProfileAccumulator,
                         ParticleProfileAccumulator)
from .tracking import DEFAULT_DISTANCE_FACTOR, BubbleTracker, tracks_to_arrays


#: Tracers released per call, unless a run spreads its budget more thinly (spread_tracers).
DEFAULT_TRACERS_PER_CALL = 20


def _lookup(obj, *keys):
    for k in keys:
        if obj is None:
            return None
        obj = obj.get(k) if isinstance(obj, dict) else getattr(obj, k, None)
    return obj


def grid_of(sim) -> Grid | None:
    """The analysis grid of a simulation (periodicity from the grid or the case), or None."""
    g = getattr(sim, "grid", None)
    if g is None:
        return None
    periodic = getattr(g, "periodic", None)
    if periodic is None:
        periodic = _lookup(getattr(sim, "case", None), "domain", "periodic")
    return Grid.from_object(g, periodic=tuple(periodic) if periodic is not None else None)


def _ranks(sim):
    from ..parallel.ranks import Ranks

    return getattr(sim, "ranks", None) or Ranks()


def _view(sim, grid):
    from ..parallel.block_view import BlockView

    return BlockView.of(sim, grid)


class _AnalysisHook:
    def __init__(self, every_steps: int, write_every: int):
        if int(every_steps) < 1:
            raise ValueError(f"every_steps = {every_steps}: must be an integer >= 1")
        self.every_steps = int(every_steps)
        self.write_every = int(write_every)
        self.calls = 0
        self.run_dir = None

    def start(self, sim) -> None:
        self.run_dir = self._writes_to(sim)

    @staticmethod
    def _writes_to(sim):
        """The run directory on the process that writes the results (rank 0), else None."""
        return getattr(sim, "run_dir", None) if _ranks(sim).root else None

    def __call__(self, sim) -> None:
        if self.run_dir is None:
            self.run_dir = self._writes_to(sim)
        self.sample(sim)
        self.calls += 1
        if self.write_every > 0 and self.calls % self.write_every == 0:
            self.write()

    def finish(self, sim) -> None:
        self.write()

    def write(self) -> None:
        folder = storage.analysis_dir(self.run_dir)
        if folder is not None:
            self.write_to(folder)

    def gathered(self, sim):
        """This hook as one process would hold it, on rank 0 (None elsewhere), for a
        checkpoint. Collective. Rank 0's results are whole already unless a hook says
        otherwise."""
        return self if _ranks(sim).root else None

    def localized(self, sim):
        """This rank's share of a hook in its one-process form (a checkpoint's)."""
        share = copy.copy(self)
        share.run_dir = self._writes_to(sim)
        return share


class BedHeightHook(_AnalysisHook):
    """Bed height (99 % of the particles below) every call -> analysis/bed_height.csv."""

    def __init__(self, every_steps: int = 100, fraction: float = DEFAULT_FRACTION,
                 write_every: int = 100):
        super().__init__(every_steps, write_every)
        self.fraction = fraction
        self.series = None

    def sample(self, sim):
        if self.series is None:
            g = grid_of(sim)
            self.series = BedHeightSeries(fraction=self.fraction,
                                          bottom=0.0 if g is None else float(g.lo[0]))
        from ..parallel.reductions import ranks_bed_height

        ranks = _ranks(sim)
        heights = np.asarray(sim.particles.position)[:, 0] - self.series.bottom
        height = ranks_bed_height(ranks, heights, self.fraction)  # every rank's particles
        if ranks.root:
            self.series.add_height(sim.time, height)

    def write_to(self, folder):
        if self.series is not None:
            storage.write_csv(folder / storage.BED_HEIGHT_FILE, "time,bed_height",
                              zip(self.series.times, self.series.heights))


class ProfileStatisticsHook(_AnalysisHook):
    """Gas and particle profiles versus height (Fig. 8) -> analysis/profiles.npz.

    particle_bin_edges: heights (from the bottom) of the particle bins; default the gas grid's
    x layers, or 100 bins up to ``particle_top`` when there is no grid.
    """

    def __init__(self, every_steps: int = 10, start_time: float = 0.0,
                 low_threshold: float = DEFAULT_LOW_THRESHOLD,
                 high_threshold: float = DEFAULT_HIGH_THRESHOLD,
                 particle_bin_edges=None, particle_top: float | None = None,
                 convergence_window: int = 20, write_every: int = 100):
        super().__init__(every_steps, write_every)
        self.start_time = start_time
        self.low_threshold, self.high_threshold = low_threshold, high_threshold
        self.particle_bin_edges = particle_bin_edges
        self.particle_top = particle_top
        self.convergence_window = convergence_window
        self.gas = None
        self.particles = None
        self.grid = None

    def sample(self, sim):
        ranks = _ranks(sim)
        position = np.asarray(sim.particles.position)
        if self.particles is None:
            self.grid = grid_of(sim)
            edges = self.particle_bin_edges
            if edges is None and self.grid is not None:
                edges = np.linspace(0.0, self.grid.length[0], self.grid.cells[0] + 1)
            if edges is None:
                highest = ranks.maximum(float(position[:, 0].max()) if len(position) else -np.inf)
                edges = np.linspace(0.0, self.particle_top or 2.0 * highest, 101)
            bottom = 0.0 if self.grid is None else float(self.grid.lo[0])
            self.particles = ParticleProfileAccumulator(edges, self.start_time, bottom,
                                                        self.convergence_window)
        fields = getattr(sim, "fields", None)
        with_gas = fields is not None and self.grid is not None
        if with_gas and self.gas is None:
            self.gas = GasProfileAccumulator(self.grid, self.start_time, self.low_threshold,
                                             self.high_threshold, self.convergence_window)
        if sim.time < self.start_time:
            return
        sums, eps_p = {}, None
        if with_gas:
            view = _view(sim, self.grid)
            eps = fields["volume_fraction"]
            for k, v in self.gas.layer_sums(eps, fields["velocity"], view.first_cell[0]).items():
                sums[f"gas_{k}"] = v
            eps_p = view.interpolate(view.ghosted(eps), position)
        for k, v in self.particles.bin_sums(position, sim.particles.velocity, eps_p).items():
            sums[f"particle_{k}"] = v
        from ..parallel.block_view import sum_on_root

        sums = sum_on_root(ranks, sums)
        if sums is None:
            return
        if with_gas:
            self.gas.add_sums(sim.time, {k: sums[f"gas_{k}"] for k in self.gas.SUMS})
        self.particles.add_sums(sim.time, {k: sums[f"particle_{k}"] for k in self.particles.SUMS})

    def arrays(self) -> dict:
        out = {}
        if self.gas is not None:
            out.update({f"gas_{k}": np.asarray(v) for k, v in self.gas.profiles().items()})
        if self.particles is not None:
            out.update({f"particle_{k}": np.asarray(v) for k, v in self.particles.profiles().items()})
        return out

    def write_to(self, folder):
        arrays = self.arrays()
        if arrays:
            storage.write_npz(folder / storage.PROFILES_FILE, **arrays)


class ResidenceTimeHook(_AnalysisHook):
    """Massless tracers from the inlet (§5.3) -> analysis/tracers.npz.

    Every call from ``start_time`` on emits ``tracers_per_call`` tracers (so that the
    ``max_tracers`` are spent on the statistics, not on the start-up transient), and every call
    advances the live ones over the time since the previous call (Heun, the velocity linear in
    time between the two calls' fields when ``time_interpolation`` is on: it keeps one copy of
    the velocity and eps_f fields).
    """

    def __init__(self, every_steps: int = 10, tracers_per_call: int = DEFAULT_TRACERS_PER_CALL, levels=None,
                 seed: int = 0, max_tracers: int = DEFAULT_MAX_TRACERS,
                 time_interpolation: bool = True, write_every: int = 100, start_time: float = 0.0):
        super().__init__(every_steps, write_every)
        self.start_time = float(start_time)
        self.tracers_per_call = tracers_per_call
        self.levels, self.seed, self.max_tracers = levels, seed, max_tracers
        self.time_interpolation = time_interpolation
        self.cloud = None
        self._previous = None  # (time, velocity copy or None, eps copy or None)

    def sample(self, sim):
        fields = getattr(sim, "fields", None)
        if fields is None:
            return
        if self.cloud is None:
            self.cloud = TracerCloud(grid_of(sim), self.levels, self.seed, self.max_tracers)
        view = _view(sim, self.cloud.grid)
        u, eps = fields["velocity"], fields["volume_fraction"]
        if self._previous is not None:
            t0, u0, e0 = self._previous
            self.cloud.advance(t0, sim.time, u, eps, u0, e0, view=view)
        if sim.time >= self.start_time:
            self.cloud.emit(sim.time, u, self.tracers_per_call, eps, view=view)
        keep = self.time_interpolation
        self._previous = (sim.time, np.array(u) if keep else None, np.array(eps) if keep else None)

    def __setstate__(self, state):
        self.__dict__.update({"start_time": 0.0, **state})  # kept before start_time: from t = 0

    def gathered(self, sim):
        """The tracers of every rank and the whole grid of the fields kept from the last call,
        on rank 0."""
        if self.cloud is None:
            return super().gathered(sim)
        view = _view(sim, self.cloud.grid)
        whole = copy.copy(self)
        whole.cloud = self.cloud.gathered(view)
        if self._previous is not None:
            t0, u0, e0 = self._previous
            whole._previous = (t0, *(None if f is None else view.gather_field(f) for f in (u0, e0)))
        return whole if view.root else None

    def without_fields(self):
        """(this hook without the whole-grid fields kept for time interpolation, those fields
        or None): a restart on several ranks hands each rank its block of them instead of the
        whole grid."""
        if self._previous is None or self._previous[1] is None and self._previous[2] is None:
            return self, None
        light = copy.copy(self)
        light._previous = (self._previous[0], None, None)
        return light, self._previous[1:]

    def with_fields(self, velocity, volume_fraction) -> None:
        """Put back the fields kept for time interpolation (this rank's blocks)."""
        self._previous = (self._previous[0], velocity, volume_fraction)

    def localized(self, sim):
        share = super().localized(sim)
        if self.cloud is None:
            return share
        view = _view(sim, self.cloud.grid)
        share.cloud = self.cloud.localized(view)
        if self._previous is not None:
            t0, u0, e0 = self._previous
            share._previous = (t0, *(None if f is None else view.block_of(f) for f in (u0, e0)))
        return share

    def write_to(self, folder):
        if self.cloud is not None:
            storage.write_npz(folder / storage.TRACERS_FILE, **self.cloud.results())


class BubbleHook(_AnalysisHook):
    """Bubble identification and tracking (§5.4) -> analysis/bubbles.npz, bubble_tracks.npz,
    bubble_events.csv.

    d_max = distance_factor |u_g(x_B0)| dt with the gas speed interpolated at each bubble's
    centre; max_distance, when given, is a fixed d_max used instead.
    """

    def __init__(self, every_steps: int = 10, cutoff: float = DEFAULT_CUTOFF,
                 distance_factor: float = DEFAULT_DISTANCE_FACTOR,
                 max_distance: float | None = None, min_cells: int = 1,
                 exclude_top: bool = True, write_every: int = 100):
        super().__init__(every_steps, write_every)
        self.cutoff, self.min_cells, self.exclude_top = cutoff, min_cells, exclude_top
        self.distance_factor, self.max_distance = distance_factor, max_distance
        self.tracker = None
        self.grid = None
        self.rows = []
        self.search_times = []  # every time bubbles were looked for, found or not

    def sample(self, sim):
        fields = getattr(sim, "fields", None)
        if fields is None:
            return
        if self.tracker is None:
            self.grid = grid_of(sim)
            self.tracker = BubbleTracker(self.grid, self.distance_factor, self.max_distance,
                                         fixed_distance=self.max_distance is not None)
        view = _view(sim, self.grid)
        eps = view.gather_field(fields["volume_fraction"])  # labelled whole, on rank 0
        bubbles = identify_bubbles(eps, self.grid, self.cutoff, self.exclude_top,
                                   min_cells=self.min_cells, time=sim.time) if view.root else None
        centre = view.broadcast(bubbles.centre if view.root else None)
        mine = view.owner(centre) == view.ranks.rank
        velocity = np.zeros((len(centre), 3))
        velocity[mine] = view.interpolate(view.ghosted(fields["velocity"]), centre[mine])
        velocity = view.sum_on_root(velocity)
        if not view.root:
            return
        speed = np.linalg.norm(velocity, axis=1)
        track = self.tracker.update(sim.time, bubbles, speed)
        self.search_times.append(float(sim.time))
        row = bubbles.as_arrays()
        row["time"] = np.full(len(bubbles), float(sim.time))
        row["track"] = track
        self.rows.append(row)

    def arrays(self) -> dict:
        if not self.rows:
            return {}
        return {k: np.concatenate([r[k] for r in self.rows]) for k in self.rows[0]}

    def write_to(self, folder):
        if self.tracker is None:
            return
        arrays = self.arrays()
        arrays["dimension"] = np.asarray(self.grid.dimension)
        arrays["search_time"] = np.asarray(self.search_times)
        storage.write_npz(folder / storage.BUBBLES_FILE, **arrays)
        storage.write_npz(folder / storage.TRACKS_FILE, **tracks_to_arrays(self.tracker.tracks))
        storage.write_csv(folder / storage.EVENTS_FILE, "time,kind,track,other",
                          ((e.time, e.kind, e.track, e.other) for e in self.tracker.events))


def standard_hooks(every_steps: int = 10, start_time: float = 0.0,
                   tracers_per_call: int = DEFAULT_TRACERS_PER_CALL) -> list:
    """All the paper's on-the-fly analyses with their defaults."""
    return [BedHeightHook(every_steps), ProfileStatisticsHook(every_steps, start_time),
            ResidenceTimeHook(every_steps, tracers_per_call, start_time=start_time), BubbleHook(every_steps)]


def spread_tracers(calls: float, budget: int = DEFAULT_MAX_TRACERS,
                   most: int = DEFAULT_TRACERS_PER_CALL) -> int:
    """Tracers per call that spread the budget over a run's calls from the statistics' start to
    its end (at least 1, at most the default): a long run then samples its whole stationary
    state, not only its first seconds."""
    return int(min(most, max(1, budget // max(int(calls), 1))))
