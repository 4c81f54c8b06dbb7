"""A restart survives what a crash or a full disk leaves behind: a truncated or empty latest
checkpoint (the newest valid one is used, the bad file kept) and a torn last CSV row."""

import logging

import numpy as np
import pytest

from fluidbed import Case, Simulation

STEPS = 300


def settling_bed():
    # a checkpoint every 100 steps (dt = 2.1e-5 s)
    return Case.load("demo-2d", ["gas.enabled=false", "analysis.enabled=false",
                                 "output.checkpoint_interval=0.0021", "output.snapshot_interval=0"])


@pytest.fixture
def interrupted(tmp_path):
    """A run stopped after STEPS steps (checkpoints at 100, 200, 300) and its uninterrupted twin."""
    whole = Simulation(settling_bed(), run_dir=tmp_path / "whole")
    whole.run(steps=STEPS + 100, progress=False)
    split = Simulation(settling_bed(), run_dir=tmp_path / "split")
    split.run(steps=STEPS, progress=False)
    split.close()
    yield tmp_path / "split", whole
    whole.close()


def continue_run(run_dir, to_step):
    sim = Simulation.restart(run_dir)
    sim.run(steps=to_step - sim.step, progress=False)
    sim.close()
    return sim


@pytest.mark.parametrize("damage", ["truncated", "empty"])
def test_a_damaged_latest_checkpoint_falls_back_to_the_previous_one(interrupted, caplog, damage):
    run_dir, whole = interrupted
    latest = run_dir / "checkpoints" / "checkpoint_000000300.h5"
    data = latest.read_bytes()
    latest.write_bytes(data[: len(data) // 3] if damage == "truncated" else b"")
    with caplog.at_level(logging.WARNING, logger="fluidbed"):
        sim = Simulation.restart(run_dir)
    assert sim.step == 200
    assert "checkpoint_000000300.h5" in caplog.text
    sim.close()
    sim = continue_run(run_dir, STEPS + 100)
    # continued from step 200, the run is still the uninterrupted one, bit for bit
    for name in ("position", "velocity"):
        assert np.array_equal(sim.particles.sorted_by_id(name), whole.particles.sorted_by_id(name))
    bad = [p for p in (run_dir / "checkpoints").iterdir() if p.name.startswith("checkpoint_000000300.h5")]
    assert any(p.name.endswith(".corrupt") for p in bad), "the damaged file is kept"


def test_no_valid_checkpoint_is_one_clear_error(interrupted):
    run_dir, _ = interrupted
    for path in (run_dir / "checkpoints").glob("*.h5"):
        path.write_bytes(b"")
    with pytest.raises(Exception) as err:
        Simulation.restart(run_dir)
    assert "readable checkpoints" in str(err.value)
    assert all(p.stat().st_size == 0 for p in (run_dir / "checkpoints").glob("*.h5"))


def test_a_torn_csv_row_does_not_survive_a_restart(interrupted):
    run_dir, whole = interrupted
    diagnostics = run_dir / "diagnostics.csv"
    diagnostics.write_text(diagnostics.read_text() + "30")  # a crash mid-row: "301,..." torn in its step
    continue_run(run_dir, STEPS + 100)
    rows = [line.split(",") for line in diagnostics.read_text().splitlines()]
    assert all(len(r) == len(rows[0]) for r in rows)
    table = np.loadtxt(diagnostics, delimiter=",", skiprows=1)
    assert np.array_equal(table[:, 0], np.arange(1, STEPS + 101))
    assert np.array_equal(table, np.loadtxt(whole.run_dir / "diagnostics.csv", delimiter=",", skiprows=1))
