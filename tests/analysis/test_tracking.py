"""Tracking of synthetic rising bubbles; merges and splits."""

import numpy as np
import pytest

from fluidbed.analysis.bubbles import identify_bubbles
from fluidbed.analysis.grid import Grid
from fluidbed.analysis.tracking import (BubbleTracker, filter_tracks, rise_velocities,
                                        tracks_from_arrays, tracks_to_arrays)
from synthetic import DENSE, paint_ellipsoid

GRID = Grid(lo=[0, 0, 0], length=[0.1, 0.05, 0.05 / 200], cells=[400, 200, 1])
DT = 0.005


def field(discs):
    eps = np.full(GRID.cells, DENSE)
    for x, y, r in discs:
        paint_ellipsoid(eps, GRID, np.array([x, y, 0.0]), (r, r), np.eye(2))
    return eps


def test_rising_bubbles_recover_rise_velocity():
    # (x0, y0, radius, rise velocity, lateral velocity); the third crosses y = Ly. The steps
    # are not whole cells (dx = 0.25 mm), so the discrete shapes differ from frame to frame
    bubbles = [(0.010, 0.0101, 0.004, 0.213, 0.0), (0.020, 0.0302, 0.006, 0.287, 0.0),
               (0.015, 0.0480, 0.005, 0.251, 0.083)]
    tracker = BubbleTracker(GRID, distance_factor=2.0)
    for k in range(12):
        t = k * DT
        discs = [(x0 + v * t, y0 + w * t, r) for x0, y0, r, v, w in bubbles]
        found = identify_bubbles(field(discs), GRID, time=t)
        assert len(found) == 3
        # the gas at a bubble moves at about its rise velocity: d_max = 2 |u_g| dt
        speed = np.full(len(found), 0.3)
        tracker.update(t, found, gas_speed=speed)
    assert len(tracker.tracks) == 3 and not tracker.events
    rv = rise_velocities(tracker.tracks, GRID)
    for t in tracker.tracks:
        assert len(t) == 12
        d = t.diameters[0]
        k = int(np.argmin([abs(2 * b[2] - d) for b in bubbles]))
        sel = rv["track"] == t.id
        # centres are exact to a fraction of a cell (0.25 mm): dx / (2 dt) bounds the error
        np.testing.assert_allclose(rv["rise_velocity"][sel], bubbles[k][3], atol=0.1 * 2.5e-4 / DT)
        np.testing.assert_allclose(rv["velocity"][sel, 1], bubbles[k][4], atol=0.1 * 2.5e-4 / DT)
        assert abs(rv["rise_velocity"][sel].mean() - bubbles[k][3]) < 0.01 * bubbles[k][3]
    # saving and reloading keeps the tracks
    again = tracks_from_arrays(tracks_to_arrays(tracker.tracks))
    assert [len(t) for t in again] == [len(t) for t in tracker.tracks]
    np.testing.assert_allclose(again[1].centres[5], tracker.tracks[1].centres[5])


def test_merge_and_split_are_reported():
    tracker = BubbleTracker(GRID, max_distance=0.006)
    # two bubbles side by side approach and merge, the merged one rises then splits
    frames = [[(0.03, 0.020, 0.004), (0.03, 0.030, 0.004)],
              [(0.032, 0.0215, 0.004), (0.032, 0.0285, 0.004)],
              [(0.034, 0.025, 0.006)],
              [(0.036, 0.025, 0.006)],
              [(0.038, 0.021, 0.0035), (0.038, 0.029, 0.0035)],
              [(0.040, 0.019, 0.0035), (0.040, 0.031, 0.0035)],
              []]
    for k, discs in enumerate(frames):
        tracker.update(k * DT, identify_bubbles(field(discs), GRID, time=k * DT))
    kinds = [e.kind for e in tracker.events]
    assert kinds.count("merge") == 1 and kinds.count("split") == 1
    merged = [t for t in tracker.tracks if t.end == "merged"]
    assert len(merged) == 1 and merged[0].merged_into is not None
    child = [t for t in tracker.tracks if t.parent is not None]
    assert len(child) == 1
    assert all(t.end in ("merged", "vanished") for t in tracker.tracks)  # the last frame is empty
    # short tracks are filtered out; the merged-then-split track survives a 3-point filter
    assert len(filter_tracks(tracker.tracks, min_points=3)) >= 1
    assert filter_tracks(tracker.tracks, min_points=10) == []


def test_tracker_needs_a_distance():
    tracker = BubbleTracker(GRID)
    found = identify_bubbles(field([(0.03, 0.02, 0.004)]), GRID)
    tracker.update(0.0, found)
    with pytest.raises(ValueError, match="max_distance"):
        tracker.update(DT, found)
