"""SIGTERM (what a batch system sends before its time limit, or `kill`) stops `fluidbed run`
after its current chunk of steps with the checkpoint a finished run writes, exit status 143 and
one line saying how to continue; the restart then ends bit for bit where the uninterrupted run
does. Sim.request_stop() does the same from Python."""

import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest

from fluidbed import Case, Simulation

BED = ["--set", "output.checkpoint_interval=10", "--set", "output.snapshot_interval=0"]


def latest_checkpoint(run_dir):
    path = sorted((run_dir / "checkpoints").glob("checkpoint_*.h5"))[-1]
    with h5py.File(path, "r") as f:
        order = np.argsort(f["id"][...])
        return int(f.attrs["step"]), {k: f[k][...][order] for k in ("id", "position", "velocity")}


def cli(*args):
    return [sys.executable, "-m", "fluidbed.cli", "run", *args]


def test_sigterm_stops_with_a_checkpoint_and_the_restart_ends_where_the_whole_run_does(tmp_path):
    out = tmp_path / "stopped"
    run = subprocess.Popen(cli("demo-2d", *BED, "--steps", "1000000", "--out", str(out)),
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    diagnostics = out / "diagnostics.csv"
    deadline = time.time() + 120
    while time.time() < deadline and (not diagnostics.exists() or len(diagnostics.read_text().splitlines()) < 50):
        time.sleep(0.2)
    run.send_signal(signal.SIGTERM)
    _, stderr = run.communicate(timeout=120)
    assert run.returncode == 128 + signal.SIGTERM, stderr
    assert "fluidbed: stopped: SIGTERM at step" in stderr and f"fluidbed run --restart {out}" in stderr
    stop_step, _ = latest_checkpoint(out)
    assert 0 < stop_step < 1000000 and stop_step % 5 == 0  # at a whole gas step
    more = 100
    done = subprocess.run(cli("--restart", str(out), "--steps", str(more)), capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    whole = tmp_path / "whole"
    done = subprocess.run(cli("demo-2d", *BED, "--steps", str(stop_step + more), "--out", str(whole)),
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    (got_step, got), (want_step, want) = latest_checkpoint(out), latest_checkpoint(whole)
    assert got_step == want_step == stop_step + more
    for key in want:
        np.testing.assert_array_equal(got[key], want[key], err_msg=key)


def test_request_stop_ends_run_after_the_current_chunk(tmp_path):
    sim = Simulation(Case.load("demo-2d", ["output.snapshot_interval=0"]), run_dir=tmp_path / "run")

    class StopAt:
        every_steps = 5
        asked = False

        def __call__(self, sim):
            if sim.step >= 50 and not self.asked:
                sim.request_stop("a test")
                self.asked = True
    sim.add_hook(StopAt())
    sim.run(steps=100000, progress=False)
    assert sim.stopped == "a test" and 50 <= sim.step < 100000
    assert latest_checkpoint(tmp_path / "run")[0] == sim.step
    sim.run(steps=10, progress=False)  # a later run() runs
    assert sim.stopped is None
    sim.close()
