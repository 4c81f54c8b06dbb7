"""validation/keep.sh: a campaign run packed into the repository continues from a fresh tree bit
for bit, with its accumulated statistics, as the run that never stopped."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np

VALIDATION = Path(__file__).resolve().parents[2] / "validation"


def campaign(tree, end_time):
    env = os.environ | {"PYTHON": sys.executable, "END_TIME": str(end_time)}
    done = subprocess.run([str(tree / "run.sh"), "demo-2d", "--set", "output.checkpoint_interval=0.005",
                           "--set", "analysis.start_time=0.0"], env=env, check=True, capture_output=True, text=True)
    return done.stdout + done.stderr


def latest_checkpoint(run: Path) -> dict:
    path = sorted((run / "checkpoints").glob("checkpoint_*.h5"))[-1]
    with h5py.File(path) as f:
        return {k: f[k][()] for k in f if isinstance(f[k], h5py.Dataset)} | {"name": path.name}


def tree(path: Path) -> Path:
    path.mkdir()
    for script in ("run.sh", "keep.sh"):
        shutil.copy(VALIDATION / script, path / script)
    return path


def test_a_kept_run_restored_into_a_fresh_tree_continues_as_the_run_that_never_stopped(tmp_path):
    whole = tree(tmp_path / "whole")
    campaign(whole, end_time=0.02)

    first = tree(tmp_path / "first")
    campaign(first, end_time=0.0125)  # checkpoints at 0.005, 0.01 and the end
    run = first / "runs" / "demo-2d"
    last = sorted((run / "checkpoints").glob("checkpoint_*.h5"))[-1]
    for stale in run.glob(f"checkpoints/*_{last.stem.split('_')[1]}.*"):
        stale.unlink()  # keep the one at 0.01 s: the time series then run past it
    kept = subprocess.run([str(first / "keep.sh"), "demo-2d"], check=True, capture_output=True, text=True)
    assert "kept demo-2d" in kept.stdout

    fresh = tree(tmp_path / "fresh")
    shutil.copytree(first / "state", fresh / "state")
    said = campaign(fresh, end_time=0.02)  # no run directory: restored from state/demo-2d, then continued
    assert "restored" in said and "restarted from checkpoint_" in said

    one, two = latest_checkpoint(whole / "runs" / "demo-2d"), latest_checkpoint(fresh / "runs" / "demo-2d")
    assert one["name"] == two["name"]
    for key in ("position", "velocity", "gas_pressure", "gas_superficial_velocity_0"):
        assert np.array_equal(one[key], two[key])
    for name in ("coupling.csv", "analysis/bed_height.csv"):
        assert (whole / "runs" / "demo-2d" / name).read_bytes() == (fresh / "runs" / "demo-2d" / name).read_bytes()
    with np.load(whole / "runs/demo-2d/analysis/profiles.npz") as a, np.load(fresh / "runs/demo-2d/analysis/profiles.npz") as b:
        assert sorted(a.files) == sorted(b.files) and all(np.array_equal(a[k], b[k], equal_nan=True) for k in a.files)
