"""A coupled bed (particles, gas and the exchange between them) on 2 and 3 ranks against one
process: after 20 gas steps of demo-2d (the lateral direction cut into 12 + 12 and 8 + 8 + 8
cells) and 10 of demo-3d, every particle (matched by id) and every gas field agrees to 1e-10
relative, and every gas step's record to 1e-9 (measured 1e-13 to 1e-12: the FFT across ranks and the reductions add in another
order than one process). On the ranks, the momentum the gas receives
equals the particles' explicit exchange force and the mollified solid volume the particles'
volume, to round-off, with particles depositing across rank seams (coupled_ranks.py). And the
minimum-fluidization balance holds with the bed split across two ranks."""

import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fluidbed import _core

MPIRUN = shutil.which("mpirun")
pytestmark = pytest.mark.skipif(
    MPIRUN is None or not getattr(_core, "with_hypre", False),
    reason="no hypre: the core was built without MPI or hypre, or mpirun is missing")
SCRIPT = Path(__file__).with_name("coupled_ranks.py")
STEPS = {"demo-2d": 20, "demo-3d": 10}


def run(ranks, case, out, *overrides):
    pytest.importorskip("mpi4py")
    command = [sys.executable, str(SCRIPT), case, str(STEPS[case]), str(out), *overrides]
    if ranks > 1:
        command = [MPIRUN, "--allow-run-as-root", "--oversubscribe", "-np", str(ranks), "-x", "OMP_NUM_THREADS=1",
                   *command]
    done = subprocess.run(command, capture_output=True, text=True, timeout=300, cwd=out.parent)
    assert done.returncode == 0, done.stdout + done.stderr
    assert sorted(int(r) for r in re.findall(r"ok (\d+)", done.stdout)) == list(range(ranks))
    return done.stdout, np.load(out)


@pytest.fixture(scope="module")
def one_process(tmp_path_factory):
    where = tmp_path_factory.mktemp("one")
    return {case: run(1, case, where / f"{case}.npz")[1] for case in STEPS}


@pytest.mark.parametrize("case, ranks, overrides", [
    ("demo-2d", 2, []), ("demo-2d", 3, []), ("demo-3d", 2, []),
    ("demo-2d", 2, ["gas.pressure_solver='hypre'"]),  # the iterative solve across ranks
])
def test_the_same_bed_as_one_process(tmp_path, one_process, case, ranks, overrides):
    out, got = run(ranks, case, tmp_path / "ranks.npz", *overrides)
    assert_same_bed(out, got, one_process[case])


POLYDISPERSE = ["particles.size_distribution.kind='discrete'", "particles.size_distribution.diameters=[1.5e-4, 3e-4]",
                "particles.size_distribution.fractions=[0.75, 0.25]", "particles.initial.solid_fraction=0.1"]


def test_a_polydisperse_bed_as_one_process(tmp_path):
    """The local Sauter mean of the polydisperse drag, mollified and sampled across the seam."""
    _, want = run(1, "demo-2d", tmp_path / "one.npz", *POLYDISPERSE)
    out, got = run(2, "demo-2d", tmp_path / "two.npz", *POLYDISPERSE)
    assert_same_bed(out, got, want)


@pytest.mark.parametrize("integrator", ["verlet", "rk2"])
def test_a_frictional_coupled_bed_as_one_process(tmp_path, integrator):
    """Spins and springs across the seam, with the gas."""
    frictional = ["particles.friction=0.3", f"time.integrator='{integrator}'"]
    _, want = run(1, "demo-2d", tmp_path / "one.npz", *frictional)
    out, got = run(2, "demo-2d", tmp_path / "two.npz", *frictional)
    assert_same_bed(out, got, want)


def assert_same_bed(out, got, want):
    np.testing.assert_array_equal(got["id"], want["id"])
    for key in ("position", "velocity", "gas_volume_fraction", "gas_pressure",
                *(f"gas_superficial_velocity_{c}" for c in range(3))):
        scale = max(np.abs(want[key]).max(), 1e-300)
        assert np.abs(got[key] - want[key]).max() <= 1e-10 * scale, key
    # every gas step's record (coupling.csv), reduced over the ranks inside the core's loop: the
    # bed height is an order statistic over all ranks' particles, found by a bisection of counts
    exchange = max(np.abs(want[f"diagnostic_exchange_{c}"]).max() for c in "xyz")
    for key in (k for k in want.files if k.startswith("diagnostic_")):
        scale = exchange if "exchange" in key else max(np.abs(want[key]).max(), 1e-300)
        assert got[key].shape == want[key].shape and np.abs(got[key] - want[key]).max() <= 1e-9 * scale, key
    received = float(re.search(r"momentum received / given - 1: ([0-9.e+-]+)", out).group(1))
    solid = float(re.search(r"solid volume mollified / particles' - 1: ([0-9.e+-]+)", out).group(1))
    assert received < 1e-12 and solid < 1e-12, out


def test_minimum_fluidization_balance_on_two_ranks(tmp_path):
    """The balance of tests/coupling/test_minimum_fluidization.py with the bed split across two
    ranks: fixed at 0.6 U*, the pressure drop is the Beetstra drag at the settled packing within
    3 %; floating at 1.5 U*, it is the bed's weight per area within 1 % (fluidization_ranks.py;
    measured 1.008 and 1.003)."""
    pytest.importorskip("mpi4py")
    command = [MPIRUN, "--allow-run-as-root", "--oversubscribe", "-np", "2", "-x", "OMP_NUM_THREADS=1",
               sys.executable, str(SCRIPT.with_name("fluidization_ranks.py"))]
    done = subprocess.run(command, capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert done.returncode == 0, done.stdout + done.stderr
    ratios = dict(re.findall(r"U = ([0-9.]+) U\*: pressure drop / expected = ([0-9.]+)", done.stdout))
    assert float(ratios["0.6"]) == pytest.approx(1.0, abs=0.03), done.stdout
    assert float(ratios["1.5"]) == pytest.approx(1.0, abs=0.01), done.stdout
