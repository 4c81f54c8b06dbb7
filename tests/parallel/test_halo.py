"""The halo exchange across ranks (cpp/core/block_halo.hpp) on 2, 3 and 4 ranks, cutting the
vertical walled direction, periodic seams between two and three blocks, and corners where two
cuts meet; the checks run on each rank (halo_ranks.py)."""

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from fluidbed import _core

MPIRUN = shutil.which("mpirun")
pytestmark = pytest.mark.skipif(MPIRUN is None or not getattr(_core, "with_mpi", False),
                                reason="no MPI: the core was built without it, or mpirun is missing")
SCRIPT = Path(__file__).with_name("halo_ranks.py")


@pytest.mark.parametrize("ranks, cells, blocks", [
    (2, "9x8x7", "2x1x1"),    # across the walled vertical
    (2, "9x8x7", "1x2x1"),    # two blocks joined by an inner seam and the periodic one
    (3, "9x8x7", "1x3x1"),    # uneven blocks around a periodic direction
    (4, "10x9x8", "1x2x2"),   # corners where two periodic cuts meet
    (3, "12x10x1", None),     # a 2-D layer, the automatic split
])
def test_fill_and_fold_on_several_ranks(ranks, cells, blocks):
    pytest.importorskip("mpi4py")
    args = [MPIRUN, "--allow-run-as-root", "--oversubscribe", "-np", str(ranks), sys.executable, str(SCRIPT), cells]
    done = subprocess.run(args + ([blocks] if blocks else []), capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr
    # the ranks' lines may interleave in the merged output
    assert sorted(int(r) for r in re.findall(r"ok (\d+) blocks", done.stdout)) == list(range(ranks))
