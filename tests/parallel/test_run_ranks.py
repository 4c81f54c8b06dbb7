"""`mpirun -np N fluidbed run` of a particle bed (no gas): the same run directory as on one
process (one snapshot series, one checkpoint, particles bit for bit), what several ranks cannot
run refused with one line, and restarts on another rank count (2 -> 1, 1 -> 2, 2 -> 3) that
continue bit for bit, frictional beds too. A coupled bed (gas and particles) on 2 ranks: the whole gas grid in its
snapshots and checkpoints, a restart on 2 ranks bit for bit, and restarts 2 -> 1 and 1 -> 2
that continue as the uninterrupted run within the round-off its pressure solves leave."""

import re
import shutil
from pathlib import Path
import subprocess
import sys

import h5py
import numpy as np
import pytest

from fluidbed import _core

MPIRUN = shutil.which("mpirun")
pytestmark = pytest.mark.skipif(MPIRUN is None or not getattr(_core, "with_mpi", False),
                                reason="no MPI: the core was built without it, or mpirun is missing")
# A lattice packed until its bottom row sits in the floor's force range (0.45): contacts from the first
# step, so that the order of each particle's force sum shows in the result.
BED = ["--set", "gas.enabled=false", "--set", "time.integrator='verlet'", "--set", "output.snapshot_interval=0.002",
       "--set", "particles.initial.solid_fraction=0.45"]


def fluidbed(ranks, *args, timeout=300):
    pytest.importorskip("mpi4py")
    cmd = [sys.executable, "-m", "fluidbed.cli", *args]
    if ranks > 1:
        # one thread per rank: ranks beyond the cores already share them
        cmd = [MPIRUN, "--allow-run-as-root", "--oversubscribe", "-x", "OMP_NUM_THREADS=1", "-np", str(ranks), *cmd]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


def final_particles(run_dir):
    path = sorted((run_dir / "checkpoints").glob("checkpoint_*.h5"))[-1]
    with h5py.File(path, "r") as f:
        order = np.argsort(f["id"][...])
        return {k: f[k][...][order] for k in ("id", "position", "velocity")}


def reference_run(tmp_path_factory, name, settings):
    """300 steps of demo-2d on one process with these settings: the run directory."""
    out = tmp_path_factory.mktemp(name) / "run"
    done = fluidbed(1, "run", "demo-2d", *settings, "--steps", "300", "--out", str(out))
    assert done.returncode == 0, done.stderr
    return out


@pytest.fixture(scope="module")
def one_process(tmp_path_factory):
    return reference_run(tmp_path_factory, "one", BED)


@pytest.mark.parametrize("ranks, decomposition", [(2, None), (3, "[3, 1]")])
def test_a_run_on_several_ranks_writes_the_run_of_one(tmp_path, one_process, ranks, decomposition):
    out = tmp_path / "run"
    extra = ["--set", f"numerics.decomposition={decomposition}"] if decomposition else []
    done = fluidbed(ranks, "run", "demo-2d", *BED, *extra, "--steps", "300", "--out", str(out))
    assert done.returncode == 0, done.stderr
    assert done.stdout.count("run directory:") == 1  # rank 0 speaks for the run
    assert f"{ranks} ranks, blocks" in done.stderr
    got, want = final_particles(out), final_particles(one_process)
    for name in ("id", "position", "velocity"):
        np.testing.assert_array_equal(got[name], want[name])
    snapshots = sorted(p.name for p in (out / "snapshots").glob("*.h5"))
    assert snapshots == sorted(p.name for p in (one_process / "snapshots").glob("*.h5"))
    with h5py.File(out / "snapshots" / snapshots[-1], "r") as f:
        assert len(f["particles/id"]) == len(want["id"])
    rows = [len(open(d / "diagnostics.csv").read().splitlines()) for d in (out, one_process)]
    assert rows[0] == rows[1]


# blocks of two cells, 0.6 mm wide: narrower than the particles' contact reach and two bins
NARROW = BED + ["--set", "domain.length=[0.009, 0.0018]", "--set", "domain.cells=[24, 6]",
                "--set", "particles.initial.height=0.004", "--set", "numerics.decomposition=[1, 3]"]


@pytest.mark.parametrize("ranks, setting, message", [
    (2, ["--set", "gas.pressure_solver='multigrid'"], "gas.pressure_solver"),  # a one-process solver
    (2, BED + ["--set", "numerics.decomposition=[1, 3]"], "numerics.decomposition"),  # 3 blocks, 2 ranks
    (3, NARROW, "built-in demo-2d = 'demo-2d': refused by the solver: a block along y is"),
])
def test_what_several_ranks_cannot_run_is_refused_before_anything_is_written(tmp_path, ranks, setting, message):
    out = tmp_path / "run"
    done = fluidbed(ranks, "run", "demo-2d", *setting, "--steps", "5", "--out", str(out))
    assert done.returncode == 2
    assert done.stderr.count(f"fluidbed: error: {message}") == 1, done.stderr  # one line, from rank 0
    assert not out.exists()


@pytest.mark.parametrize("first, then", [(2, 1), (1, 2), (2, 3)])
def test_a_restart_on_another_rank_count_continues_bit_for_bit(tmp_path, one_process, first, then):
    out = tmp_path / "run"
    assert fluidbed(first, "run", "demo-2d", *BED, "--steps", "150", "--out", str(out)).returncode == 0
    done = fluidbed(then, "run", "--restart", str(out), "--steps", "150")
    assert done.returncode == 0, done.stderr
    got, want = final_particles(out), final_particles(one_process)
    for name in ("id", "position", "velocity"):
        np.testing.assert_array_equal(got[name], want[name])


# Frictional: the packed bed's lasting contacts keep their springs across the restart and the
# seams, and the walls' springs go with the particles.
FRICTIONAL = BED + ["--set", "particles.friction=0.4", "--set", "particles.wall_friction=0.3"]


def final_spins(run_dir):
    path = sorted((run_dir / "checkpoints").glob("checkpoint_*.h5"))[-1]
    with h5py.File(path, "r") as f:
        order = np.argsort(f["id"][...])
        out = {k: f[k][...][order] for k in ("id", "position", "velocity", "angular_velocity", "wall_shear")}
        ids = f["pair_spring_ids"][...]  # each rank's share in turn: sorted here as one process sorts them
        out["pair_spring_ids"] = ids[np.lexsort((ids[:, 1], ids[:, 0]))]
        return out


@pytest.fixture(scope="module")
def one_frictional(tmp_path_factory):
    return reference_run(tmp_path_factory, "one_frictional", FRICTIONAL)


@pytest.mark.parametrize("first, then", [(2, 2), (2, 1), (1, 3)])
def test_a_frictional_restart_on_any_rank_count_continues_bit_for_bit(tmp_path, one_frictional, first, then):
    out = tmp_path / "run"
    assert fluidbed(first, "run", "demo-2d", *FRICTIONAL, "--steps", "150", "--out", str(out)).returncode == 0
    assert len(final_spins(out)["pair_spring_ids"]) > 100  # lasting contacts at the restart
    done = fluidbed(then, "run", "--restart", str(out), "--steps", "150")
    assert done.returncode == 0, done.stderr
    got, want = final_spins(out), final_spins(one_frictional)
    for name in ("id", "position", "velocity", "angular_velocity", "wall_shear"):
        np.testing.assert_array_equal(got[name], want[name])
    np.testing.assert_array_equal(got["pair_spring_ids"], want["pair_spring_ids"])  # one copy of each pair


POLYDISPERSE = ["--set", "particles.size_distribution.kind='discrete'", "--set",
                "particles.size_distribution.diameters=[1.5e-4, 3e-4]", "--set",
                "particles.size_distribution.fractions=[0.75, 0.25]", "--set", "particles.initial.solid_fraction=0.1"]


def test_a_polydisperse_coupled_restart_on_two_ranks_is_bit_for_bit(tmp_path):
    """The restart reloads each rank's store: the polydisperse drag and its local Sauter mean
    must come back with it."""
    whole, half = tmp_path / "whole", tmp_path / "half"
    args = ("run", "demo-2d", *POLYDISPERSE, "--set", "numerics.threads=1")
    assert fluidbed(2, *args, "--steps", "100", "--out", str(whole)).returncode == 0
    assert fluidbed(2, *args, "--steps", "50", "--out", str(half)).returncode == 0
    done = fluidbed(2, "run", "--restart", str(half), "--steps", "50")
    assert done.returncode == 0, done.stderr
    got, want = final_state(half), final_state(whole)
    for name in want:
        np.testing.assert_array_equal(got[name], want[name], err_msg=name)


COUPLED = ["--set", "numerics.sort_interval=1", "--set", "numerics.threads=1"]


def final_state(run_dir):
    path = sorted((run_dir / "checkpoints").glob("checkpoint_*.h5"))[-1]
    with h5py.File(path, "r") as f:
        order = np.argsort(f["id"][...])
        out = {k: f[k][...][order] for k in ("id", "position", "velocity")}
        out.update({k: f[k][...] for k in f if k.startswith("gas_") and f[k].ndim == 3})
        return out


@pytest.fixture(scope="module")
def coupled_runs(tmp_path_factory):
    """200 + 200 steps of demo-2d (80 gas steps) on 2 ranks, stopped at 200, and the same 400
    steps uninterrupted on 1 and on 2 ranks."""
    where = tmp_path_factory.mktemp("coupled")
    runs = {}
    for name, ranks, steps in (("half", 2, 200), ("two", 2, 400), ("one", 1, 400)):
        done = fluidbed(ranks, "run", "demo-2d", *COUPLED, "--steps", str(steps), "--out", str(where / name))
        assert done.returncode == 0, done.stderr
        runs[name] = where / name
    return runs


def test_a_coupled_run_on_two_ranks_writes_the_whole_grid(coupled_runs):
    snapshot = sorted((coupled_runs["two"] / "snapshots").glob("*.h5"))[-1]
    with h5py.File(snapshot, "r") as f:
        assert f["fields/volume_fraction"].shape == (76, 24, 1)
        assert f["fields/velocity"].shape == (76, 24, 1, 3)
        assert np.isfinite(f["fields/pressure"][...]).all()
    state = final_state(coupled_runs["two"])
    assert state["gas_superficial_velocity_0"].shape == (77, 24, 1)  # the walled direction's n + 1 faces
    assert 0.3 < state["gas_volume_fraction"].min() < 1.0  # the bed's particles are in it


def restarted(coupled_runs, tmp_path, ranks):
    out = tmp_path / "run"
    shutil.copytree(coupled_runs["half"], out)
    done = fluidbed(ranks, "run", "--restart", str(out), "--steps", "200")
    assert done.returncode == 0, done.stderr
    assert "on-the-fly analyses resumed as they were at step 200" in done.stderr
    return final_state(out)


def test_a_coupled_restart_on_two_ranks_is_bit_for_bit(coupled_runs, tmp_path):
    got, want = restarted(coupled_runs, tmp_path, 2), final_state(coupled_runs["two"])
    for key in want:
        np.testing.assert_array_equal(got[key], want[key], err_msg=key)
    # the analyses (on rank 0) carry on too: their files are those of the uninterrupted run
    for name in ("bed_height.csv", "bubble_events.csv"):
        assert (tmp_path / "run" / "analysis" / name).read_text() == (coupled_runs["two"] / "analysis" / name).read_text()
    for name in ("profiles.npz", "tracers.npz", "bubbles.npz"):
        with np.load(tmp_path / "run" / "analysis" / name) as x, np.load(coupled_runs["two"] / "analysis" / name) as y:
            assert sorted(x.files) == sorted(y.files), name
            for key in x.files:
                np.testing.assert_array_equal(x[key], y[key], err_msg=f"{name}: {key}")


@pytest.mark.parametrize("ranks", [1, 3])
def test_a_coupled_restart_on_another_rank_count_continues(coupled_runs, tmp_path, ranks):
    """The uninterrupted runs on 1 and 2 ranks differ by round-off grown over 80 gas steps
    (measured 8e-9 in the particle velocities, 2e-10 in the gas); a restart adds nothing of
    its own to that: it stays as close to both as they are to each other."""
    got = restarted(coupled_runs, tmp_path, ranks)
    one, two = final_state(coupled_runs["one"]), final_state(coupled_runs["two"])
    np.testing.assert_array_equal(got["id"], one["id"])
    for key in one:
        if key == "id":
            continue
        scale = np.abs(one[key]).max()
        if scale == 0.0:  # the velocity across a 2-D layer
            assert not got[key].any(), key
            continue
        spread = np.abs(one[key] - two[key]).max() / scale
        assert spread < 1e-6, (key, spread)
        reference = one if ranks == 1 else two
        assert np.abs(got[key] - reference[key]).max() <= max(2 * spread, 1e-12) * scale, key
    # the analyses, their tracers handed from 2 ranks to 1 or 3, carry on as in the uninterrupted run
    assert_analyses_agree(tmp_path / "run" / "analysis", coupled_runs["one"] / "analysis")


def test_a_split_narrower_than_the_mollifier_is_refused_on_every_rank(tmp_path):
    """demo-3d's 10 lateral cells in 3 blocks of 3, 3 and 4: narrower than the kernel's 4-cell
    reach. Every rank refuses alike (the narrowest block decides), so none is left waiting."""
    out = tmp_path / "run"
    done = fluidbed(3, "run", "demo-3d", *COUPLED, "--steps", "5", "--out", str(out), timeout=120)
    assert done.returncode == 2, done.stderr
    assert done.stderr.count("the mollifier's kernel reaches 4 cells along y, more than the narrowest block of "
                             "3 cells (10 cells in 3 blocks)") == 1, done.stderr
    assert not out.exists()


def assert_analyses_agree(got, want):
    """Bed height, profiles, tracers and bubbles of two runs, to the round-off they differ by."""
    assert sorted(p.name for p in got.iterdir()) == sorted(p.name for p in want.iterdir())
    a = np.genfromtxt(want / "bed_height.csv", delimiter=",", names=True)
    b = np.genfromtxt(got / "bed_height.csv", delimiter=",", names=True)
    assert len(a) == len(b) > 0
    np.testing.assert_allclose(b["bed_height"], a["bed_height"], rtol=1e-9)
    for name in ("profiles.npz", "tracers.npz", "bubbles.npz"):
        x, y = np.load(want / name), np.load(got / name)
        assert sorted(x.files) == sorted(y.files), name
        for key in x.files:
            assert x[key].shape == y[key].shape, (name, key)
            if x[key].dtype.kind == "f" and x[key].size:
                scale = np.nanmax(np.abs(x[key])) if np.isfinite(x[key]).any() else 1.0
                np.testing.assert_allclose(y[key], x[key], rtol=0, atol=1e-6 * max(scale, 1e-300),
                                           err_msg=f"{name}:{key}")


def test_the_on_the_fly_analyses_of_two_ranks_are_those_of_one(coupled_runs):
    """Each rank runs the analyses on its own particles and block: sums and the bed height
    reduced onto rank 0, tracers handed between blocks, the gas fraction gathered for bubble
    labelling only. Bed height, profiles, tracers and bubbles of the 2-rank run are those of
    one process, to the round-off the two runs differ by."""
    one, two = coupled_runs["one"] / "analysis", coupled_runs["two"] / "analysis"
    tracers = np.load(two / "tracers.npz")
    assert np.isfinite(tracers["arrival_time"]).sum() > 100  # tracers on their way up
    assert_analyses_agree(two, one)


def test_ranks_agree_on_the_chunks_whatever_their_clocks(tmp_path):
    """Every core call ends with a collective sum: ranks that chose their chunks of steps from
    their own clocks would pair unlike collectives and hang (chunk_ranks.py)."""
    pytest.importorskip("mpi4py")
    command = [MPIRUN, "--allow-run-as-root", "--oversubscribe", "-x", "OMP_NUM_THREADS=1", "-np", "2",
               sys.executable, str(Path(__file__).with_name("chunk_ranks.py"))]
    done = subprocess.run(command, capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert done.returncode == 0, done.stdout + done.stderr
    # found anywhere in the output: mpirun may join the ranks' lines
    assert sorted(re.findall(r"ok (\d) (\d+)", done.stdout)) == [("0", "3000"), ("1", "3000")], done.stdout
