"""The on-the-fly analyses carry on across a restart (analysis/resume.py): a coupled demo-2d
run interrupted after a mid-run checkpoint (whose step is also an analysis step, where the
hooks run after the checkpoint is written) and restarted writes the very analysis files of the
uninterrupted run: bed heights, profiles with their sample counts, tracers, bubbles, tracks and
events. A restart whose [analysis] settings differ starts the analyses afresh and says so."""

import logging

import numpy as np
import pytest

from fluidbed import Case, Simulation

SETTINGS = ["analysis.every_steps=10", "output.checkpoint_interval=0.0021", "output.snapshot_interval=0"]
FILES = ("bed_height.csv", "profiles.npz", "tracers.npz", "bubbles.npz", "bubble_tracks.npz", "bubble_events.csv")


def run(run_dir, steps, settings=SETTINGS):
    sim = Simulation(Case.load("demo-2d", settings), run_dir=run_dir)
    sim.run(steps=steps, progress=False)
    sim.close()


def interrupted(tmp_path):
    """150 steps with a checkpoint at step 100, the one at 150 lost: the restart takes 100."""
    run_dir = tmp_path / "interrupted"
    run(run_dir, 150)
    for path in (run_dir / "checkpoints").glob("*000000150*"):
        path.unlink()
    return run_dir


def same_files(a, b) -> None:
    for name in FILES:
        if name.endswith(".csv"):
            assert (a / name).read_text() == (b / name).read_text(), name
            continue
        with np.load(a / name) as x, np.load(b / name) as y:
            assert sorted(x.files) == sorted(y.files), name
            for key in x.files:
                np.testing.assert_array_equal(x[key], y[key], err_msg=f"{name}: {key}")


@pytest.fixture(scope="module")
def whole(tmp_path_factory):
    run_dir = tmp_path_factory.mktemp("whole") / "run"
    run(run_dir, 200)
    return run_dir / "analysis"


def test_a_restarted_run_writes_the_analysis_files_of_the_uninterrupted_one(tmp_path, whole, caplog):
    run_dir = interrupted(tmp_path)
    with caplog.at_level(logging.INFO, logger="fluidbed"):
        sim = Simulation.restart(run_dir)
    assert sim.step == 100
    assert "on-the-fly analyses resumed as they were at step 100" in caplog.text
    sim.run(steps=100, progress=False)
    sim.close()
    with np.load(whole / "profiles.npz") as profiles:
        assert int(profiles["gas_samples"]) == 20  # every call of the 200 steps, none lost or doubled
    same_files(run_dir / "analysis", whole)


def test_other_analysis_settings_start_the_analyses_afresh(tmp_path, caplog):
    run_dir = interrupted(tmp_path)
    with caplog.at_level(logging.INFO, logger="fluidbed"):
        sim = Simulation.restart(run_dir, overrides=["analysis.every_steps=20"])
    assert "on-the-fly analyses start afresh at step 100: the [analysis] settings changed" in caplog.text
    sim.run(steps=100, progress=False)
    sim.close()
    with np.load(run_dir / "analysis" / "profiles.npz") as profiles:
        assert int(profiles["gas_samples"]) == 5  # steps 120 ... 200 only


def test_a_checkpoint_without_its_analysis_state_starts_them_afresh_and_names_the_file(tmp_path, caplog):
    run_dir = interrupted(tmp_path)
    state = run_dir / "checkpoints" / "analysis_000000100.pkl"
    state.unlink()  # copied without it
    with caplog.at_level(logging.INFO, logger="fluidbed"):
        sim = Simulation.restart(run_dir)
    assert f"on-the-fly analyses start afresh at step 100: {state} is missing" in caplog.text
    sim.close()
