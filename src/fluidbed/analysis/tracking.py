"""Bubble tracking (§5.4.1) and rise velocities (§5.4.2, Fig. 20).

A bubble B1 found at t + dt continues the bubble B0 found at t when, among all bubbles at
t + dt, B1's centre is the closest to B0's and no farther than d_max = factor |u_g(x_B0)| dt
(factor 2 in the paper); distances use the shortest periodic image. When several B0 choose the
same B1 the bubbles merged: the largest B0 continues and the others end as 'merged'. A B1 that
no B0 chose starts a new track; when it lies within d_max of a B0 whose chosen successor is
another bubble, the B0 split and the new track records it as its parent. Merges and splits are
reported as events, never errors.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .bubbles import BubbleSet
from .grid import Grid

#: d_max = DEFAULT_DISTANCE_FACTOR |u_g(x_B0)| dt (§5.4.1).
DEFAULT_DISTANCE_FACTOR = 2.0


@dataclass
class Track:
    id: int
    times: list = field(default_factory=list)
    centres: list = field(default_factory=list)
    measures: list = field(default_factory=list)
    diameters: list = field(default_factory=list)
    parent: int | None = None  # the track this one split from
    end: str = "active"  # 'active', 'merged', 'vanished' (burst, left the cut-off, dissolved)
    merged_into: int | None = None

    def __len__(self) -> int:
        return len(self.times)

    def _append(self, time, centre, measure, diameter):
        self.times.append(float(time))
        self.centres.append(np.array(centre, dtype=float))
        self.measures.append(float(measure))
        self.diameters.append(float(diameter))


@dataclass
class TrackEvent:
    time: float
    kind: str  # 'merge' or 'split'
    track: int  # the track that ended (merge) or started (split)
    other: int  # the track it merged into (merge) or split from (split)


class BubbleTracker:
    """Links successive ``BubbleSet`` objects into tracks.

    distance_factor: d_max = distance_factor |u_g(x_B0)| dt, with the gas speed at B0's centre
    passed to ``update`` alongside B0. max_distance: a fixed d_max used when no speed is given
    (or always, when ``fixed_distance`` is True).
    """

    def __init__(self, grid: Grid, distance_factor: float = DEFAULT_DISTANCE_FACTOR,
                 max_distance: float | None = None, fixed_distance: bool = False):
        self.grid = grid
        self.distance_factor = float(distance_factor)
        self.max_distance = max_distance
        self.fixed_distance = fixed_distance
        self.tracks: list[Track] = []
        self.events: list[TrackEvent] = []
        self._previous: BubbleSet | None = None
        self._previous_tracks = np.zeros(0, dtype=int)
        self._previous_speed = None
        self._previous_time = None

    def _d_max(self, dt: float, n: int) -> np.ndarray:
        if self.fixed_distance or self._previous_speed is None:
            if self.max_distance is None:
                raise ValueError("BubbleTracker: give the gas speed at the bubbles or max_distance")
            return np.full(n, float(self.max_distance))
        return self.distance_factor * np.abs(self._previous_speed) * dt

    def _new_track(self, time, bubbles, j, parent=None) -> int:
        t = Track(id=len(self.tracks), parent=parent)
        t._append(time, bubbles.centre[j], bubbles.measure[j], bubbles.equivalent_diameter[j])
        self.tracks.append(t)
        return t.id

    def update(self, time: float, bubbles: BubbleSet, gas_speed: np.ndarray | None = None) -> np.ndarray:
        """Add the bubbles found at ``time``; returns the track id of each of them.

        gas_speed: |u_g| at each of these bubbles' centres, used for d_max at the next update.
        """
        n1 = len(bubbles)
        track_of = np.full(n1, -1, dtype=int)
        prev = self._previous
        if prev is not None and len(prev) and n1:
            dt = time - self._previous_time
            d_max = self._d_max(dt, len(prev))
            sep = self.grid.minimum_image(bubbles.centre[None, :, :] - prev.centre[:, None, :])
            dist = np.linalg.norm(sep, axis=2)  # (n0, n1)
            nearest = np.argmin(dist, axis=1)
            ok = dist[np.arange(len(prev)), nearest] <= d_max
            for j in np.unique(nearest[ok]):
                claimants = np.nonzero(ok & (nearest == j))[0]
                winner = claimants[np.argmax(prev.measure[claimants])]
                tid = self._previous_tracks[winner]
                self.tracks[tid]._append(time, bubbles.centre[j], bubbles.measure[j],
                                         bubbles.equivalent_diameter[j])
                track_of[j] = tid
                for i in claimants[claimants != winner]:
                    loser = self._previous_tracks[i]
                    self.tracks[loser].end = "merged"
                    self.tracks[loser].merged_into = int(tid)
                    self.events.append(TrackEvent(time, "merge", int(loser), int(tid)))
            for tid in self._previous_tracks[~ok]:  # nothing close enough: burst or dissolved
                self.tracks[tid].end = "vanished"
            for j in np.nonzero(track_of < 0)[0]:
                near = np.nonzero(ok & (dist[:, j] <= d_max))[0]
                parent = None
                if near.size:
                    parent = int(self._previous_tracks[near[np.argmin(dist[near, j])]])
                track_of[j] = self._new_track(time, bubbles, j, parent)
                if parent is not None:
                    self.events.append(TrackEvent(time, "split", int(track_of[j]), parent))
        else:
            if prev is not None:
                for tid in self._previous_tracks:
                    if self.tracks[tid].end == "active":
                        self.tracks[tid].end = "vanished"
            for j in range(n1):
                track_of[j] = self._new_track(time, bubbles, j)
        self._previous = bubbles
        self._previous_tracks = track_of
        self._previous_speed = None if gas_speed is None else np.asarray(gas_speed, dtype=float)
        self._previous_time = float(time)
        return track_of


def filter_tracks(tracks, min_points: int = 5, min_net_rise: float = 0.0,
                  max_lateral_to_rise: float | None = None) -> list[Track]:
    """Drop the short, erratic tracks of the smallest bubbles (Fig. 15).

    Keeps tracks with at least ``min_points`` positions whose top minus bottom centre height is
    above ``min_net_rise`` and, if given, whose lateral travel over vertical rise stays below
    ``max_lateral_to_rise`` (lateral positions are compared on the shortest periodic image).
    """
    kept = []
    for t in tracks:
        if len(t) < min_points:
            continue
        c = np.asarray(t.centres)
        rise = c[-1, 0] - c[0, 0]
        if rise <= min_net_rise:
            continue
        if max_lateral_to_rise is not None:
            lateral = np.linalg.norm(c[-1, 1:] - c[0, 1:])
            if lateral > max_lateral_to_rise * rise:
                continue
        kept.append(t)
    return kept


def rise_velocities(tracks, grid: Grid) -> dict:
    """Rise velocity by central differences along each track (§5.4.2, Fig. 20).

    At every interior point i: u_B = (x_{i+1} - x_{i-1}) / (t_{i+1} - t_{i-1}) (vertical
    component; lateral displacements on the shortest periodic image), with D_e and the height of
    point i. Returns flat arrays over all tracks.
    """
    velocity, diameter, height, track_id = [], [], [], []
    for t in tracks:
        if len(t) < 3:
            continue
        c = np.asarray(t.centres)
        times = np.asarray(t.times)
        step = grid.minimum_image(np.diff(c, axis=0))
        disp = step[1:] + step[:-1]
        v = disp / (times[2:] - times[:-2])[:, None]
        velocity.append(v)
        diameter.append(np.asarray(t.diameters)[1:-1])
        height.append(c[1:-1, 0] - grid.lo[0])
        track_id.append(np.full(len(v), t.id))
    if not velocity:
        return {"velocity": np.zeros((0, 3)), "rise_velocity": np.zeros(0),
                "equivalent_diameter": np.zeros(0), "height": np.zeros(0),
                "track": np.zeros(0, dtype=int)}
    v = np.concatenate(velocity)
    return {"velocity": v, "rise_velocity": v[:, 0], "equivalent_diameter": np.concatenate(diameter),
            "height": np.concatenate(height), "track": np.concatenate(track_id)}


def tracks_to_arrays(tracks) -> dict:
    """Flat arrays (one row per tracked position) for saving with numpy.savez."""
    rows = [(t.id, ti, *c, m, d) for t in tracks for ti, c, m, d in
            zip(t.times, t.centres, t.measures, t.diameters)]
    a = np.asarray(rows, dtype=float).reshape(-1, 7)
    return {"track": a[:, 0].astype(int), "time": a[:, 1], "centre": a[:, 2:5], "measure": a[:, 5],
            "equivalent_diameter": a[:, 6],
            "track_parent": np.array([-1 if t.parent is None else t.parent for t in tracks], dtype=int),
            "track_end": np.array([t.end for t in tracks], dtype="U8"),
            "track_merged_into": np.array([-1 if t.merged_into is None else t.merged_into
                                           for t in tracks], dtype=int)}


def tracks_from_arrays(data) -> list[Track]:
    """Inverse of ``tracks_to_arrays``."""
    n = len(data["track_parent"])
    tracks = [Track(id=i, parent=None if data["track_parent"][i] < 0 else int(data["track_parent"][i]),
                    end=str(data["track_end"][i]),
                    merged_into=None if data["track_merged_into"][i] < 0 else int(data["track_merged_into"][i]))
              for i in range(n)]
    for k, t in zip(data["track"], range(len(data["track"]))):
        tracks[k]._append(data["time"][t], data["centre"][t], data["measure"][t],
                          data["equivalent_diameter"][t])
    return tracks
