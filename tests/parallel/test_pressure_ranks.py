"""The pressure solve across ranks (cpp/poisson/hypre_poisson.hpp) on 1, 2 and 3 ranks: the
walled-vertical, lateral-periodic layer, a 3-D box periodic in y and z, a fully periodic box
and a layer with a Dirichlet (outflow) top, cut along the walled direction, across periodic
seams and into uneven blocks. On each, rank 0 gathers the solution and checks it against the
single-process MultigridCG and an independent numpy residual (pressure_ranks.py)."""

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from fluidbed import _core

MPIRUN = shutil.which("mpirun")
pytestmark = pytest.mark.skipif(
    MPIRUN is None or not getattr(_core, "with_hypre", False),
    reason="no hypre: the core was built without MPI or hypre, or mpirun is missing")
SCRIPT = Path(__file__).with_name("pressure_ranks.py")


def run_ranks(ranks, *args):
    pytest.importorskip("mpi4py")
    command = [MPIRUN, "--allow-run-as-root", "--oversubscribe", "-np", str(ranks), sys.executable, str(SCRIPT)]
    done = subprocess.run(command + [str(a) for a in args], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr
    # the ranks' lines may interleave in the merged output
    assert sorted(int(r) for r in re.findall(r"ok (\d+)", done.stdout)) == list(range(ranks))
    return done.stdout


@pytest.mark.parametrize("case", ["layer", "box", "periodic", "outflow"])
@pytest.mark.parametrize("ranks", [1, 2, 3])
def test_matches_multigrid_on_the_automatic_split(case, ranks):
    assert "solution" in run_ranks(ranks, case, "auto")


@pytest.mark.parametrize("ranks, case, blocks", [
    (2, "layer", "1x2x1"),     # the periodic direction cut in two: both seams are rank seams
    (3, "layer", "1x3x1"),     # 19 periodic cells in uneven blocks 6, 6, 7
    (3, "box", "1x1x3"),       # the third direction's periodic seam
    (2, "periodic", "2x1x1"),  # fully periodic, cut along x
    (3, "outflow", "3x1x1"),   # uneven blocks 7, 7, 8 up to the Dirichlet top
])
def test_matches_multigrid_across_periodic_seams(ranks, case, blocks):
    assert "solution" in run_ranks(ranks, case, blocks)


@pytest.mark.parametrize("ranks", [1, 3])
@pytest.mark.parametrize("case", ["box-smg", "outflow-smg"])
def test_smg_preconditioner(case, ranks):
    assert "solution" in run_ranks(ranks, case, "auto", "smg")


def test_refusals_name_the_value():
    # searched in the whole output: mpirun may join the ranks' lines
    refused = [run_ranks(3, "errors")]
    assert "HyprePoisson: 3 blocks along x is too fine a split for 5 cells: every block needs at least 2 cells " \
           "(at most 2 blocks)" in refused[0]
    assert any("3 blocks along y is too fine a split for 5 cells" in m for m in refused)
    assert any("3 blocks along z, which holds a single cell" in m for m in refused)
    assert any("communicator has 3 ranks but the decomposition has 1 blocks" in m for m in refused)
    assert any("smg cannot take the periodic y direction of 15 cells" in m for m in refused)
    assert any("'amg' is not one of pfmg, smg" in m for m in refused)
