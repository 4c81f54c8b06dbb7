"""Bubbles cut by rank seams are found whole: each rank holds its block of a synthetic gas
volume fraction field, rank 0 gathers and labels it, and the bubbles (count and areas) are
those found in the whole field on one process."""

import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fluidbed import _core
from fluidbed.analysis.bubbles import identify_bubbles
from fluidbed.analysis.grid import Grid

MPIRUN = shutil.which("mpirun")
pytestmark = pytest.mark.skipif(MPIRUN is None or not getattr(_core, "with_mpi", False),
                                reason="no MPI: the core was built without it, or mpirun is missing")
HERE = Path(__file__).parent


@pytest.mark.parametrize("ranks, blocks", [(2, "1x2x1"), (3, "1x3x1"), (2, "2x1x1")])
def test_a_bubble_cut_by_a_seam_is_found_whole(ranks, blocks):
    pytest.importorskip("mpi4py")
    sys.path.insert(0, str(HERE))
    try:
        from bubble_field import synthetic_field
    finally:
        sys.path.pop(0)
    cells = [40, 40, 1]
    whole = synthetic_field(cells)
    want = identify_bubbles(whole, Grid([0, 0, 0], [c * 1e-3 for c in cells], cells, (False, True, True)))
    # the discs' areas, pi r^2 with r = 6 and 4 cells of 1 mm (to the cells' staircase)
    assert sorted(want.measure) == pytest.approx([np.pi * 4e-3**2, np.pi * 6e-3**2], rel=0.06)
    args = [MPIRUN, "--allow-run-as-root", "--oversubscribe", "-np", str(ranks), sys.executable,
            str(HERE / "bubble_ranks.py"), "x".join(map(str, cells)), blocks]
    done = subprocess.run(args, capture_output=True, text=True, timeout=120, cwd=HERE)
    assert done.returncode == 0, done.stdout + done.stderr
    found = re.search(r"bubbles (\d+) (.*)", done.stdout)
    assert found and int(found.group(1)) == 2
    areas = sorted(float(v) for v in found.group(2).split())
    assert areas == pytest.approx(sorted(want.measure), rel=1e-12)
