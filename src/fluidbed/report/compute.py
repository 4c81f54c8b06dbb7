"""Everything the report shows, from the hooks' outputs where a run has them, else recomputed
from the snapshots (one snapshot in memory at a time)."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..analysis.bed_height import BedHeightSeries
from ..analysis.bubbles import identify_bubbles
from ..analysis.grid import Grid, interpolate
from ..analysis.residence_time import TracerCloud
from ..analysis.statistics import GasProfileAccumulator, ParticleProfileAccumulator
from ..analysis.tracking import BubbleTracker, tracks_from_arrays
from .run_data import (CaseParameters, case_parameters, grid_from_case, read_case,
                       read_hook_outputs, read_snapshot, snapshot_paths)

#: Tracers released per snapshot when residence times are recomputed from snapshots.
SNAPSHOT_TRACERS = 200


@dataclass
class RunAnalysis:
    params: CaseParameters
    grid: Grid | None
    snapshot_times: np.ndarray
    start_time: float
    bed_height: BedHeightSeries
    gas_profiles: dict | None = None
    particle_profiles: dict | None = None
    tracers: dict | None = None
    bubbles: dict | None = None  # flat per-bubble arrays (time, measure, equivalent_diameter, ...)
    bubble_times: np.ndarray | None = None  # every time at which bubbles were looked for
    tracks: list = field(default_factory=list)
    events: dict | None = None
    notes: list = field(default_factory=list)

    @property
    def dimension(self) -> int:
        return 3 if self.grid is None else self.grid.dimension


def resolved_bubbles(run: RunAnalysis, min_diameter: float) -> RunAnalysis:
    """The run with only the bubbles of equivalent diameter D_e >= min_diameter [m], and the
    tracks whose median D_e is that large: the voids of one or two cells, narrower than the
    width over which the mollification spreads a particle, left out (docs/validation.md).
    min_diameter <= 0: the run as it is, every bubble the cut-off of Eq. 24 finds."""
    if min_diameter <= 0 or run.bubbles is None:
        return run
    diameter = np.asarray(run.bubbles["equivalent_diameter"])
    keep = diameter >= min_diameter
    bubbles = {k: (np.asarray(v)[keep] if np.ndim(v) and len(v) == len(keep) else v)
               for k, v in run.bubbles.items()}
    tracks = [t for t in run.tracks if len(t) and np.median(t.diameters) >= min_diameter]
    note = f"Bubbles and tracks of D_e below {min_diameter:.3g} m left out."
    return replace(run, bubbles=bubbles, tracks=tracks, notes=[*run.notes, note])


def _unprefix(arrays: dict, prefix: str) -> dict | None:
    out = {k[len(prefix):]: v for k, v in arrays.items() if k.startswith(prefix)}
    return out or None


def analyse_run(run_dir, start_time: float = 0.0) -> RunAnalysis:
    case = read_case(run_dir)
    params = case_parameters(case)
    hooks = read_hook_outputs(run_dir)
    paths = snapshot_paths(run_dir)
    bed = BedHeightSeries()
    result = RunAnalysis(params=params, grid=None, snapshot_times=np.zeros(0),
                         start_time=start_time, bed_height=bed)
    gas = particles = tracker = cloud = None
    bubble_rows, bubble_times, times = [], [], []
    previous = None
    need_tracers = "tracers" not in hooks
    need_bubbles = "bubbles" not in hooks
    for path in paths:
        snap = read_snapshot(path, params.periodic)
        times.append(snap.time)
        g = snap.grid
        if result.grid is None and g is not None:
            result.grid = g
        bottom = 0.0 if g is None else g.lo[0]
        bed.bottom = bottom
        bed.add(snap.time, snap.position)
        if particles is None:
            top = g.length[0] if g is not None else 2.0 * snap.position[:, 0].max()
            nbins = g.cells[0] if g is not None else 100
            particles = ParticleProfileAccumulator(np.linspace(0.0, top, nbins + 1), start_time,
                                                   bottom)
        f = snap.fields or {}
        has_gas = g is not None and "volume_fraction" in f and "velocity" in f
        eps_p = None
        if has_gas:
            eps, u = f["volume_fraction"], f["velocity"]
            if gas is None:
                gas = GasProfileAccumulator(g, start_time)
            gas.add(snap.time, eps, u)
            if snap.time >= start_time:
                eps_p = interpolate(g, eps, snap.position)
            if need_bubbles:
                bubbles = identify_bubbles(eps, g, time=snap.time)
                if tracker is None:
                    tracker = BubbleTracker(g)
                speed = np.linalg.norm(interpolate(g, u, bubbles.centre), axis=1)
                track = tracker.update(snap.time, bubbles, speed)
                row = bubbles.as_arrays()
                row["time"] = np.full(len(bubbles), snap.time)
                row["track"] = track
                bubble_rows.append(row)
                bubble_times.append(snap.time)
            if need_tracers:
                if cloud is None:
                    cloud = TracerCloud(g, seed=0)
                if previous is not None:
                    cloud.advance(previous[0], snap.time, u, eps, previous[1], previous[2])
                cloud.emit(snap.time, u, SNAPSHOT_TRACERS, eps)
                previous = (snap.time, u, eps)
        particles.add(snap.time, snap.position, snap.velocity, eps_p)
    result.snapshot_times = np.asarray(times)
    if result.grid is None:  # statistics kept without snapshots (validation/results/)
        result.grid = grid_from_case(case, params.periodic)

    if "bed_height" in hooks and len(hooks["bed_height"]["time"]):
        bed.times = list(hooks["bed_height"]["time"])
        bed.heights = list(hooks["bed_height"]["bed_height"])
        result.notes.append("Bed height from the on-the-fly hook (analysis/bed_height.csv).")
    profiles = hooks.get("profiles", {})
    if _unprefix(profiles, "gas_"):
        result.gas_profiles = _unprefix(profiles, "gas_")
        result.notes.append("Gas profiles from the on-the-fly hook (analysis/profiles.npz).")
    elif gas is not None:
        result.gas_profiles = gas.profiles()
        result.notes.append(f"Gas profiles recomputed from {gas.samples} snapshots.")
    if _unprefix(profiles, "particle_"):
        result.particle_profiles = _unprefix(profiles, "particle_")
    elif particles is not None:
        result.particle_profiles = particles.profiles()

    if "tracers" in hooks:
        result.tracers = hooks["tracers"]
        result.notes.append("Residence times from the on-the-fly tracers (analysis/tracers.npz).")
    elif cloud is not None and cloud.alive + len(cloud.emission_time) > 0:
        result.tracers = cloud.results()
        result.notes.append("Residence times recomputed by advecting tracers between snapshots: "
                            "trustworthy only when snapshots are much closer than the flow time "
                            "scales; attach ResidenceTimeHook for the paper's method.")
    if "bubbles" in hooks:
        b = hooks["bubbles"]
        result.bubbles = {k: v for k, v in b.items() if k not in ("dimension", "search_time")}
        result.bubble_times = b["search_time"]
        if "bubble_tracks" in hooks:
            result.tracks = tracks_from_arrays(hooks["bubble_tracks"])
        result.events = hooks.get("bubble_events")
        result.notes.append("Bubbles from the on-the-fly hook (analysis/bubbles.npz).")
    elif tracker is not None:
        result.bubbles = {k: np.concatenate([r[k] for r in bubble_rows]) for k in bubble_rows[0]}
        result.bubble_times = np.asarray(bubble_times)
        result.tracks = tracker.tracks
        result.events = {"kind": np.array([e.kind for e in tracker.events])}
        result.notes.append("Bubbles identified in the snapshots; tracks (and rise velocities) "
                            "are meaningful only if snapshots are close in time.")
    if result.gas_profiles is None:
        result.notes.append("No gas fields in this run: gas statistics, residence times and "
                            "bubbles are skipped.")
    return result
