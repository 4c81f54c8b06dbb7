"""Files the analyses write into a run directory (``RUN_DIR/analysis/``), written atomically.

| file | content |
|---|---|
| ``bed_height.csv`` | ``time,bed_height`` per call |
| ``profiles.npz`` | gas (``gas_*``) and particle (``particle_*``) profiles of statistics.py |
| ``tracers.npz`` | ``levels``, ``emission_time``, ``arrival_time``, ``path_integral`` |
| ``bubbles.npz`` | one row per bubble found: ``time``, ``track``, ``centre``, ``measure``, ... |
| ``bubble_tracks.npz`` | tracks (tracking.tracks_to_arrays) |
| ``bubble_events.csv`` | ``time,kind,track,other``: merges and splits |
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

ANALYSIS_FOLDER = "analysis"
BED_HEIGHT_FILE = "bed_height.csv"
PROFILES_FILE = "profiles.npz"
TRACERS_FILE = "tracers.npz"
BUBBLES_FILE = "bubbles.npz"
TRACKS_FILE = "bubble_tracks.npz"
EVENTS_FILE = "bubble_events.csv"


def analysis_dir(run_dir) -> Path | None:
    if run_dir is None:
        return None
    d = Path(run_dir) / ANALYSIS_FOLDER
    d.mkdir(parents=True, exist_ok=True)
    return d


def _atomic(path: Path, write) -> Path:
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix="." + path.name, suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def write_npz(path, **arrays) -> Path:
    return _atomic(path, lambda f: np.savez_compressed(f, **arrays))


def write_csv(path, header: str, rows) -> Path:
    def write(f):
        f.write((header + "\n").encode())
        for row in rows:
            f.write((",".join(str(v) for v in row) + "\n").encode())
    return _atomic(path, write)


def read_csv(path) -> dict:
    """Columns of a small numeric-or-text CSV as numpy arrays (numbers where they parse)."""
    lines = Path(path).read_text().strip().splitlines()
    names = lines[0].split(",")
    cols = list(zip(*(ln.split(",") for ln in lines[1:]))) if len(lines) > 1 else [()] * len(names)
    out = {}
    for name, col in zip(names, cols):
        try:
            out[name] = np.asarray(col, dtype=float)
        except ValueError:
            out[name] = np.asarray(col)
    return out
