"""Smaller promises of a run: the API checks where a run should stop like the CLI, a rounded
step count is said, the bed height is one definition everywhere, and `import fluidbed` leaves
OpenMP's wait policy alone."""

import logging
import math
import subprocess
import sys

import numpy as np
import pytest

from fluidbed import Case, CaseError, Simulation
from fluidbed.analysis.storage import read_csv


@pytest.mark.parametrize("target", [{"end_time": math.nan}, {"end_time": math.inf}, {"end_time": -1.0},
                                    {"steps": -5}, {"steps": 2.5}, {"steps": 10, "end_time": 0.1}])
def test_the_api_checks_where_a_run_should_stop(target):
    sim = Simulation(Case.load("demo-2d", ["gas.enabled=false", "analysis.enabled=false"]))
    with pytest.raises(CaseError):
        sim.run(progress=False, **target)
    assert sim.step == 0


def test_steps_rounded_to_whole_gas_steps_are_said(caplog):
    sim = Simulation(Case.load("demo-2d", ["analysis.enabled=false"]))
    with caplog.at_level(logging.INFO, logger="fluidbed"):
        sim.run(steps=1, progress=False)
    assert sim.step == 5
    assert "running 5 particle steps instead of 1" in caplog.text


def test_the_bed_height_is_one_definition(tmp_path):
    case = Case.load("demo-2d", ["analysis.every_steps=5"])
    sim = Simulation(case, run_dir=tmp_path / "run")
    sim.run(steps=100, progress=False)
    sim.close()
    hook = read_csv(tmp_path / "run" / "analysis" / "bed_height.csv")
    coupling = read_csv(tmp_path / "run" / "coupling.csv")
    common, in_hook, in_coupling = np.intersect1d(hook["time"], coupling["time"], return_indices=True)
    assert len(common) >= 10
    assert np.array_equal(hook["bed_height"][in_hook], coupling["bed_height"][in_coupling])


def test_import_leaves_the_openmp_wait_policy_alone():
    code = "import os, fluidbed; print(os.environ.get('GOMP_SPINCOUNT'))"
    env = {k: v for k, v in __import__("os").environ.items() if k != "GOMP_SPINCOUNT"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    assert out.stdout.strip() == "None"
