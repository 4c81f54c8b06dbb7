"""A run ends with where its time went: the time stepping (with the coupled step's parts), the
analyses and the rest, which add up to the run's wall time (simulation/run_time.py)."""

import logging
import time

import pytest

from fluidbed import Case, Simulation


def test_the_parts_of_a_run_add_up_to_its_time(caplog, tmp_path):
    sim = Simulation(Case.load("demo-2d"), run_dir=tmp_path / "run")
    start = time.perf_counter()
    with caplog.at_level(logging.INFO, logger="fluidbed"):
        sim.run(steps=200, progress=False)
    wall = time.perf_counter() - start
    s = sim._run_time.shares(sim)
    assert s["total"] <= wall
    assert s["stepping"] + s["hooks"] + s["rest"] == pytest.approx(s["total"], rel=1e-9)
    assert 0.0 < s["stepping"] < s["total"] and s["hooks"] > 0.0  # demo-2d runs its analyses
    assert s["rest"] > 0.0  # its snapshots and checkpoint
    # the coupled step's parts are timed inside the stepping
    assert set(s["parts"]) >= {"mollification", "gas solver"}
    assert 0.5 * s["stepping"] < sum(s["parts"].values()) <= s["stepping"]
    (line,) = [r.getMessage() for r in caplog.records if r.getMessage().startswith("run time")]
    assert "time stepping" in line and "mollification" in line and "on-the-fly analyses" in line
