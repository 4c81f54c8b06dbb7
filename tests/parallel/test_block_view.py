"""What the on-the-fly analyses read of a rank's block (fluidbed.parallel.block_view) on 2, 3
and 4 ranks, against the whole-grid functions of one process: ghost layers, interpolation,
ownership, reductions, and tracers that migrate across every seam, through a checkpoint and
onto another rank count, bit for bit (block_view_ranks.py)."""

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
SCRIPT = Path(__file__).with_name("block_view_ranks.py")


@pytest.mark.parametrize("ranks, cells, blocks", [
    (2, "12x8x6", "1x2x1"),   # a lateral cut: an inner seam and the periodic one
    (3, "12x8x6", "3x1x1"),   # the walled vertical cut twice: tracers rise through both seams
    (4, "12x8x6", "1x2x2"),   # corners where two periodic cuts meet
    (3, "12x9x1", "1x3x1"),   # a 2-D layer, uneven blocks
])
def test_analyses_read_their_block_as_one_process_reads_the_grid(ranks, cells, blocks):
    pytest.importorskip("mpi4py")
    args = [MPIRUN, "--allow-run-as-root", "--oversubscribe", "-x", "OMP_NUM_THREADS=1", "-np", str(ranks),
            sys.executable, str(SCRIPT), cells, blocks]
    done = subprocess.run(args, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    found = re.findall(r"ok (\d+) tracers (\d+)", done.stdout)  # the ranks' lines may interleave
    assert sorted(int(r) for r, _ in found) == list(range(ranks)), done.stdout
    assert len({n for _, n in found}) == 1 and int(found[0][1]) > 0
