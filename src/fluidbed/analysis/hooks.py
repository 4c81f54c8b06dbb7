"""The analyses as simulation hooks (protocol in ``fluidbed.simulation.hooks``).

Each hook runs every ``every_steps`` steps, reads ``sim.time``, ``sim.particles``,
``sim.fields`` and ``sim.grid``, and writes its results into ``sim.run_dir/analysis/``
(see ``storage``) every ``write_every`` calls and at ``finish``. A hook that needs the gas
fields does nothing while ``sim.fields`` is None (particle-only runs).
"""

from __future__ import annotations

import numpy as np

from . import storage
from .bed_height import DEFAULT_FRACTION, BedHeightSeries
from .bubbles import DEFAULT_CUTOFF, identify_bubbles
from .grid import Grid, interpolate
from .residence_time import DEFAULT_MAX_TRACERS, TracerCloud
from .statistics import (DEFAULT_HIGH_THRESHOLD, DEFAULT_LOW_THRESHOLD, GasProfileAccumulator,
                         ParticleProfileAccumulator)
from .tracking import DEFAULT_DISTANCE_FACTOR, BubbleTracker, tracks_to_arrays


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


class _AnalysisHook:
    def __init__(self, every_steps: int, write_every: int):
        if int(every_steps) < 1:
            raise ValueError(f"every_steps = {every_steps}: must be an integer >= 1")
        self.every_steps = int(every_steps)
        self.write_every = int(write_every)
        self.calls = 0
        self.run_dir = None

    def start(self, sim) -> None:
        self.run_dir = getattr(sim, "run_dir", None)

    def __call__(self, sim) -> None:
        if self.run_dir is None:
            self.run_dir = getattr(sim, "run_dir", None)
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
        self.series.add(sim.time, sim.particles.position)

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
        if self.particles is None:
            self.grid = grid_of(sim)
            edges = self.particle_bin_edges
            if edges is None and self.grid is not None:
                edges = np.linspace(0.0, self.grid.length[0], self.grid.cells[0] + 1)
            if edges is None:
                top = self.particle_top or 2.0 * float(np.max(sim.particles.position[:, 0]))
                edges = np.linspace(0.0, top, 101)
            bottom = 0.0 if self.grid is None else float(self.grid.lo[0])
            self.particles = ParticleProfileAccumulator(edges, self.start_time, bottom,
                                                        self.convergence_window)
        fields = getattr(sim, "fields", None)
        eps_p = None
        if fields is not None and self.grid is not None:
            if self.gas is None:
                self.gas = GasProfileAccumulator(self.grid, self.start_time, self.low_threshold,
                                                 self.high_threshold, self.convergence_window)
            self.gas.add(sim.time, fields["volume_fraction"], fields["velocity"])
            if sim.time >= self.start_time:
                eps_p = interpolate(self.grid, fields["volume_fraction"], sim.particles.position)
        self.particles.add(sim.time, sim.particles.position, sim.particles.velocity, eps_p)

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

    Every call emits ``tracers_per_call`` tracers and advances all of them over the time since
    the previous call (Heun, the velocity linear in time between the two calls' fields when
    ``time_interpolation`` is on: it keeps one copy of the velocity and eps_f fields).
    """

    def __init__(self, every_steps: int = 10, tracers_per_call: int = 20, levels=None,
                 seed: int = 0, max_tracers: int = DEFAULT_MAX_TRACERS,
                 time_interpolation: bool = True, write_every: int = 100):
        super().__init__(every_steps, write_every)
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
        u, eps = fields["velocity"], fields["volume_fraction"]
        if self._previous is not None:
            t0, u0, e0 = self._previous
            self.cloud.advance(t0, sim.time, u, eps, u0, e0)
        self.cloud.emit(sim.time, u, self.tracers_per_call, eps)
        keep = self.time_interpolation
        self._previous = (sim.time, np.array(u) if keep else None, np.array(eps) if keep else None)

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
        bubbles = identify_bubbles(fields["volume_fraction"], self.grid, self.cutoff,
                                   self.exclude_top, min_cells=self.min_cells, time=sim.time)
        speed = np.linalg.norm(interpolate(self.grid, fields["velocity"], bubbles.centre), axis=1)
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


def standard_hooks(every_steps: int = 10, start_time: float = 0.0) -> list:
    """All the paper's on-the-fly analyses with their defaults."""
    return [BedHeightHook(every_steps), ProfileStatisticsHook(every_steps, start_time),
            ResidenceTimeHook(every_steps), BubbleHook(every_steps)]
