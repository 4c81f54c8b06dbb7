"""Snapshots and checkpoints of several ranks, written by all ranks at once: one part per rank
and an index of HDF5 virtual datasets that joins them into whole arrays (io/ranked_file.py).
The index reads as the one process's file: the same particles (matched by id) and the whole gas
grid, every cell placed where one process has it (to the 1e-10 of the coupled identity); the
XDMF names datasets the index holds. A failed write on one rank raises on all and leaves the
previous file whole; a checkpoint that lacks a part is passed over on restart, and the restart
(3 -> 2 ranks) continues as the uninterrupted runs; a restart on another rank count reads only
the parts near each rank's block; --overwrite removes the parts."""

import re
import shutil
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from fluidbed import Case, _core
from fluidbed.io import checkpoints
from fluidbed.io.checkpoints import CheckpointError, read_checkpoint, read_checkpoint_share
from fluidbed.parallel import near_block

MPIRUN = shutil.which("mpirun")
pytestmark = pytest.mark.skipif(MPIRUN is None or not getattr(_core, "with_mpi", False),
                                reason="no MPI: the core was built without it, or mpirun is missing")
HERE = Path(__file__).parent
RUN = ["--set", "numerics.sort_interval=1", "--set", "numerics.threads=1", "--set", "output.snapshot_interval=0.001",
       "--set", "output.checkpoint_interval=0.001", "--steps", "100"]


def launch(ranks, *args, timeout=300):
    pytest.importorskip("mpi4py")
    cmd = [sys.executable, *args]
    if ranks > 1:
        cmd = [MPIRUN, "--allow-run-as-root", "--oversubscribe", "-x", "OMP_NUM_THREADS=1", "-np", str(ranks), *cmd]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


def fluidbed(ranks, *args):
    done = launch(ranks, "-m", "fluidbed.cli", *args)
    assert done.returncode == 0, done.stdout + done.stderr
    return done


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    where = tmp_path_factory.mktemp("output")
    fluidbed(3, "run", "demo-2d", *RUN, "--out", str(where / "three"))
    fluidbed(1, "run", "demo-2d", *RUN, "--out", str(where / "one"))
    return {"three": where / "three", "one": where / "one"}


def test_a_failed_write_on_one_rank_raises_on_all_and_keeps_the_file(tmp_path):
    out = launch(3, str(HERE / "ranked_file_ranks.py"), str(tmp_path)).stdout
    assert "rows equal: True" in out and "field equal: True" in out and "virtual: True" in out, out
    assert "parts: 3" in out and "shapes: (6, 2) (5, 4, 3)" in out, out
    assert out.count("raised: no space left on the last rank's disk") == 3, out
    assert "label after the failed write: first ; field equal: True" in out, out
    assert "part folders: 1" in out, out  # the failed write's parts are gone


def whole_files(run_dir):
    return sorted((run_dir / "snapshots").glob("snapshot_*.h5")) + sorted((run_dir / "checkpoints").glob("checkpoint_*.h5"))


def test_each_file_of_three_ranks_is_an_index_of_three_parts(runs):
    files = whole_files(runs["three"])
    assert len(files) >= 5  # snapshots at steps 0, 50, 100 and checkpoints at 50, 100
    for path in files:
        folders = list(path.parent.glob(f"{path.stem}.parts-*"))
        assert len(folders) == 1 and sorted(p.name for p in folders[0].iterdir()) == [
            "rank_00000.h5", "rank_00001.h5", "rank_00002.h5"]
        with h5py.File(path, "r") as f:
            ids = f["particles/id"][...] if "particles" in f else f["id"][...]
            np.testing.assert_array_equal(np.sort(ids), np.arange(len(ids)))  # none lost, none twice
            fields = [f[k] for k in ("fields/volume_fraction", "fields/pressure", "gas_volume_fraction") if k in f]
            for field in fields:
                assert field.is_virtual and np.all(np.isfinite(field[...]))  # every cell written by a rank


def test_the_index_reads_as_the_file_of_one_process(runs):
    last = [sorted((runs[k] / "snapshots").glob("snapshot_*.h5"))[-1] for k in ("three", "one")]
    assert last[0].name == last[1].name
    got, want = (h5py.File(p, "r") for p in last)
    with got, want:
        order = [np.argsort(f["particles/id"][...]) for f in (got, want)]
        for name in ("id", "position", "velocity", "diameter"):
            a, b = (f[f"particles/{name}"][...][o] for f, o in zip((got, want), order))
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-10 * np.abs(b).max())
        for group in ("fields", "paraview"):
            for name in want[group]:
                b = want[f"{group}/{name}"][...]
                np.testing.assert_allclose(got[f"{group}/{name}"][...], b, rtol=0, atol=1e-10 * np.abs(b).max())


def test_the_xdmf_names_datasets_the_index_holds(runs):
    text = (runs["three"] / "snapshots.xdmf").read_text()
    items = re.findall(r'Dimensions="([0-9 ]+)"[^>]*Format="HDF">(snapshots/[^:]+):(/[^<]+)<', text)
    assert len(items) > 10
    for dims, file, dataset in items:
        with h5py.File(runs["three"] / file, "r") as f:
            assert f[dataset].shape == tuple(int(n) for n in dims.split()), (file, dataset)


def test_a_restart_passes_over_a_checkpoint_that_lacks_a_part(runs, tmp_path):
    run_dir = tmp_path / "run"
    shutil.copytree(runs["three"], run_dir)
    checkpoints = sorted((run_dir / "checkpoints").glob("checkpoint_*.h5"))
    newest = checkpoints[-1]
    next(newest.parent.glob(f"{newest.stem}.parts-*")).joinpath("rank_00001.h5").unlink()
    with pytest.raises(CheckpointError, match="lacks 1 of its parts"):
        read_checkpoint(newest)
    done = fluidbed(2, "run", "--restart", str(run_dir), "--steps", "50")  # 3 -> 2 ranks, from step 50 to 100
    assert "lacks 1 of its parts" in done.stderr
    assert f"restarted from {checkpoints[-2].name}" in done.stderr
    # the uninterrupted runs on 3 ranks and on 1 differ by round-off; the restart on 2 adds none of its own
    got, three, one = (read_checkpoint(sorted((d / "checkpoints").glob("checkpoint_*.h5"))[-1])[0]
                       for d in (run_dir, runs["three"], runs["one"]))
    assert got["step"] == three["step"] == one["step"] == 100
    order = [np.argsort(state["id"]) for state in (got, three, one)]
    for key in ("position", "velocity", "gas_volume_fraction", "gas_pressure", "gas_superficial_velocity_0"):
        a, b, c = (state[key][o] if state[key].ndim <= 2 else state[key] for state, o in zip((got, three, one), order))
        scale = np.abs(c).max()
        spread = np.abs(b - c).max() / scale
        assert np.abs(a - b).max() <= max(2 * spread, 1e-12) * scale, (key, spread)


def test_a_restart_on_two_ranks_reads_only_the_parts_near_each_block(runs, monkeypatch):
    monkeypatch.setattr(checkpoints, "CHUNK_ROWS", 100)  # several chunks per part
    path = sorted((runs["three"] / "checkpoints").glob("checkpoint_*.h5"))[-1]
    case = Case.load(runs["three"] / "case.toml")
    whole, _ = read_checkpoint(path)
    decomposition = _core.Decomposition(case.cells, [1, 2, 1], case.periodic)

    def owners(position):
        return _core.particle_owners(decomposition, [0.0, 0.0, 0.0], case.box_length, case.periodic,
                                     np.ascontiguousarray(position))
    for rank in range(2):
        share, count = read_checkpoint_share(path, near_block(case, decomposition, rank))
        assert count == len(whole["id"])
        assert set(whole["id"][owners(whole["position"]) == rank]) <= set(share["id"])  # every particle it owns
        assert len(share["id"]) < count  # but not all: two of the three parts
        assert len(set(share["order_key"])) == len(share["id"])
        # kept as they are read: its own rows only, with the keys of the common storage order
        mine, _ = read_checkpoint_share(path, near_block(case, decomposition, rank), lambda p: owners(p) == rank)
        in_common_order = mine["id"][np.argsort(mine["order_key"])]
        np.testing.assert_array_equal(in_common_order, whole["id"][owners(whole["position"]) == rank])
    one = sorted((runs["one"] / "checkpoints").glob("checkpoint_*.h5"))[-1]
    share, count = read_checkpoint_share(one, near_block(case, decomposition, 0))
    np.testing.assert_array_equal(share["order_key"], np.arange(count))  # one process's file: every row, its place


def test_overwrite_removes_the_parts(runs, tmp_path):
    run_dir = tmp_path / "run"
    shutil.copytree(runs["three"], run_dir)
    fluidbed(1, "run", "demo-2d", "--steps", "2", "--out", str(run_dir), "--overwrite")
    assert not list(run_dir.glob("*/*.parts-*"))
