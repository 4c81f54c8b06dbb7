"""Under mpirun: the MPI installation works, and the launcher's rank count is read from its
environment (a run under mpirun decomposes instead of running N times over into one folder)."""

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from fluidbed.parallel import launched_ranks

MPIRUN = shutil.which("mpirun")
needs_mpi = pytest.mark.skipif(MPIRUN is None, reason="no mpirun (Open MPI) on this machine")


def mpirun(ranks: int, *args, timeout=120):
    cmd = [MPIRUN, "--allow-run-as-root", "--oversubscribe", "-np", str(ranks), sys.executable, *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


@needs_mpi
def test_mpi4py_sees_every_rank():
    pytest.importorskip("mpi4py")
    code = "from mpi4py import MPI; c = MPI.COMM_WORLD; print(f'<{c.allreduce(c.Get_rank() + 1)}>')"
    done = mpirun(3, "-c", code)
    assert done.returncode == 0, done.stderr
    assert re.findall(r"<(\d+)>", done.stdout) == ["6", "6", "6"]  # 1 + 2 + 3 on every rank (lines may interleave)


def test_one_process_is_one_rank(monkeypatch):
    for name in ("OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE"):
        monkeypatch.delenv(name, raising=False)
    assert launched_ranks() == 1
    monkeypatch.setenv("PMI_SIZE", "4")
    assert launched_ranks() == 4


@needs_mpi
@pytest.mark.parametrize("refusing", [0, 2])
def test_a_refusal_on_one_rank_alone_ends_every_rank(refusing):
    """A check that fails on one rank while the others wait in a collective call: that rank
    says why, naming itself, and ends the run on every rank instead of leaving them waiting
    (mpirun returns with the refusal's status 2)."""
    pytest.importorskip("mpi4py")
    done = mpirun(3, str(Path(__file__).with_name("local_refusal_ranks.py")), str(refusing), timeout=180)
    assert done.returncode == 2, done.stdout + done.stderr
    assert f"fluidbed: error: rank {refusing}: numerics.threads = 99: refused by this rank's own check" in done.stderr
