"""validation/keep.sh: a campaign run packed into the repository continues from a fresh clone bit
for bit, with its accumulated statistics."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np

VALIDATION = Path(__file__).resolve().parents[2] / "validation"


def campaign(tmp_path, *args, end_time):
    env = os.environ | {"PYTHON": sys.executable, "END_TIME": str(end_time)}
    done = subprocess.run([str(tmp_path / "run.sh"), "demo-2d", "--set", "output.checkpoint_interval=0.005",
                           "--set", "analysis.start_time=0.0", *args], env=env, check=True, capture_output=True,
                          text=True)
    return done.stdout + done.stderr


def latest_checkpoint(run: Path) -> dict:
    path = sorted((run / "checkpoints").glob("checkpoint_*.h5"))[-1]
    with h5py.File(path) as f:
        return {k: f[k][()] for k in f if isinstance(f[k], h5py.Dataset)} | {"name": path.name}


def test_a_kept_run_restored_into_a_fresh_tree_continues_bit_for_bit(tmp_path):
    for script in ("run.sh", "keep.sh"):
        shutil.copy(VALIDATION / script, tmp_path / script)
    runs = tmp_path / "runs"
    campaign(tmp_path, end_time=0.01)
    kept = subprocess.run([str(tmp_path / "keep.sh"), "demo-2d"], check=True, capture_output=True, text=True)
    assert "kept demo-2d" in kept.stdout
    (runs / "demo-2d").rename(runs / "whole")
    said = campaign(tmp_path, end_time=0.02)  # no run directory: restored from state/demo-2d, then continued
    assert "restored" in said and "restarted from checkpoint_" in said
    (runs / "demo-2d").rename(runs / "demo-2d-restored")
    (runs / "whole").rename(runs / "demo-2d")
    campaign(tmp_path, end_time=0.02)  # the original run continued from its own checkpoint
    one, two = latest_checkpoint(runs / "demo-2d"), latest_checkpoint(runs / "demo-2d-restored")
    assert one["name"] == two["name"]
    for key in ("position", "velocity", "gas_pressure", "gas_superficial_velocity_0"):
        assert np.array_equal(one[key], two[key])
    for name in ("coupling.csv", "analysis/profiles.npz", "analysis/bed_height.csv"):
        assert (runs / "demo-2d" / name).read_bytes() == (runs / "demo-2d-restored" / name).read_bytes()
