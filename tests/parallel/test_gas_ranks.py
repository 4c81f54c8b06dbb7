"""The gas solver on a block of a decomposed grid (core/rank_block.hpp), on 2 and 3 ranks:
Taylor-Green decay (second order in space), the fluidized-bed column (inflow at the bottom,
outflow at the top, periodic sides; 2-D and 3-D) and a duct between no-slip walls, cut across
periodic seams, along the walled vertical (uneven blocks) and across the walls' direction.
On each, every step's outflow carries the inflow minus the storage to 1e-12 and the discrete
continuity residual stays at round-off, and after the run every face velocity and the pressure
agree with one process on the whole grid to 1e-10 relative (gas_ranks.py; measured 1e-13)."""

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
SCRIPT = Path(__file__).with_name("gas_ranks.py")


def run_ranks(ranks, *args):
    pytest.importorskip("mpi4py")
    command = [MPIRUN, "--allow-run-as-root", "--oversubscribe", "-np", str(ranks), "-x", "OMP_NUM_THREADS=1",
               sys.executable, str(SCRIPT)]
    done = subprocess.run(command + [str(a) for a in args], capture_output=True, text=True, timeout=180)
    assert done.returncode == 0, done.stdout + done.stderr
    assert sorted(int(r) for r in re.findall(r"ok (\d+)", done.stdout)) == list(range(ranks))
    return done.stdout


@pytest.mark.parametrize("ranks, case, blocks", [
    (2, "column", "1x2x1"),      # the lateral periodic direction cut: both seams are rank seams
    (3, "column", "3x1x1"),      # the walled vertical cut into 10, 11, 11 cells: inflow and outflow blocks
    (3, "column-3d", "1x1x3"),   # the contiguous direction's periodic seam
    (2, "column-3d", "1x2x1"),
    (2, "duct", "1x2x1"),        # a cut between no-slip walls
    (3, "duct", "3x1x1"),
    (3, "taylor-green", "3x1x1"),
    (1, "column-3d", "1x1x1"),   # one block through MPI: hypre on one rank
])
def test_matches_one_process(ranks, case, blocks):
    out = run_ranks(ranks, case, blocks, "hypre")
    differences = [float(v) for v in re.findall(r": ([0-9.e+-]+) relative", out)]
    assert len(differences) == 4 and max(differences) < 1e-10, out


@pytest.mark.parametrize("ranks, case, blocks", [
    (2, "column", "1x2x1"),
    (3, "column", "1x3x1"),      # uneven lateral blocks 4, 4, 4 and x-slabs 10, 11, 11
    (3, "column-3d", "1x1x3"),
    (2, "column-3d", "1x2x1"),
])
def test_fft_across_ranks_matches_one_process(ranks, case, blocks):
    """The direct solve across ranks (poisson/rank_fft_poisson.hpp), which the lateral cuts of a
    lateral-periodic box take by default."""
    out = run_ranks(ranks, case, blocks, "fft")
    differences = [float(v) for v in re.findall(r": ([0-9.e+-]+) relative", out)]
    assert len(differences) == 4 and max(differences) < 1e-10, out


def test_taylor_green_second_order_across_ranks():
    errors = []
    for n in (16, 32):
        out = run_ranks(2, "taylor-green", "2x1x1", "hypre", n)
        errors.append(float(re.search(r"taylor-green error ([0-9.e+-]+)", out).group(1)))
    order = np.log2(errors[0] / errors[1])
    assert order > 1.9, (errors, order)


def test_one_rank_solvers_refused_on_several():
    out = run_ranks(2, "errors", "1x2x1")  # searched whole: mpirun may join the ranks' lines
    assert out.count("refused: ") == 1, out
    assert "refused: gas: pressure_solver 'multigrid' runs on one rank; several ranks take 'fft' (lateral cuts " \
           "of a lateral-periodic box), 'hypre' or 'auto' (the first that applies)" in out, out
