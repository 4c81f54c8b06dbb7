"""Nothing a user owns is lost: a folder is a run only with fluidbed's marker, --overwrite
removes only what fluidbed wrote, and a refused run leaves nothing behind."""

import subprocess
import sys

import pytest

from fluidbed import cli
from fluidbed.io.run_directory import MARKER

QUICK = ["demo-2d", "--steps", "5", "--set", "analysis.enabled=false"]


def run_cli(*args) -> int:
    return cli.main(["run", *args])


def test_a_user_folder_is_never_treated_as_a_run(tmp_path, capsys):
    mine = tmp_path / "mine"
    (mine / "analysis").mkdir(parents=True)
    (mine / "analysis" / "bubbles.npz").write_text("my own analysis")
    (mine / "log.txt").write_text("my notes")
    assert run_cli(*QUICK, "--out", str(mine), "--overwrite") == 2
    assert "no fluidbed run marker" in capsys.readouterr().err
    assert (mine / "log.txt").read_text() == "my notes"
    assert (mine / "analysis" / "bubbles.npz").read_text() == "my own analysis"
    assert sorted(p.name for p in mine.iterdir()) == ["analysis", "log.txt"]


def test_overwrite_removes_only_what_fluidbed_wrote(tmp_path, capsys):
    run = tmp_path / "run"
    assert run_cli(*QUICK, "--out", str(run)) == 0
    (run / "notes.txt").write_text("keep me")
    (run / "snapshots" / "my_view.pvsm").write_text("keep me too")
    (run / "case.toml").write_text("# edited by hand\n")
    assert run_cli(*QUICK, "--out", str(run), "--overwrite") == 0
    assert "removed" in capsys.readouterr().err
    assert (run / "notes.txt").read_text() == "keep me"
    assert (run / "snapshots" / "my_view.pvsm").read_text() == "keep me too"
    assert (run / "case.toml").read_text().startswith("# fluidbed case")  # the new run's own
    assert (run / MARKER).is_file()


def test_without_overwrite_a_run_is_kept(tmp_path, capsys):
    run = tmp_path / "run"
    assert run_cli(*QUICK, "--out", str(run)) == 0
    before = {p: p.read_bytes() for p in run.rglob("*") if p.is_file()}
    assert run_cli(*QUICK, "--out", str(run)) == 2
    assert "already holds a run" in capsys.readouterr().err
    assert {p: p.read_bytes() for p in run.rglob("*") if p.is_file()} == before


@pytest.mark.parametrize("bad", [["--steps", "-5"], ["--end-time", "nan"], ["--end-time", "-1"],
                                 ["--set", "time.integrator='euler'"]])
def test_a_refused_run_writes_nothing(tmp_path, capsys, bad):
    out = tmp_path / "run"
    args = ["demo-2d", "--out", str(out), *bad]
    assert run_cli(*args) == 2
    assert capsys.readouterr().err.count("\n") == 1  # one line
    assert not out.exists()


def test_out_onto_a_file_is_refused(tmp_path, capsys):
    target = tmp_path / "results.csv"
    target.write_text("1,2,3\n")
    assert run_cli(*QUICK, "--out", str(target)) == 2
    assert "is an existing file" in capsys.readouterr().err
    assert target.read_text() == "1,2,3\n"


def test_an_unwritable_run_folder_is_one_line(capsys):
    # /proc refuses new folders even to root, which ignores permission bits
    assert run_cli(*QUICK, "--out", "/proc/fluidbed-run") != 0
    err = capsys.readouterr().err
    assert "Traceback" not in err and "fluidbed: error: cannot write" in err


def test_a_closed_pipe_is_not_an_error():
    shell = f"{sys.executable} -m fluidbed.cli cases --keys | head -n 1"
    done = subprocess.run(["bash", "-o", "pipefail", "-c", shell], capture_output=True, text=True)
    assert done.stdout.strip() == "[top level]"
    assert done.stderr == "" and done.returncode == 0


def test_a_restart_marks_a_run_written_before_the_marker(tmp_path):
    run = tmp_path / "run"
    assert run_cli(*QUICK, "--out", str(run)) == 0
    (run / MARKER).unlink()
    assert cli.main(["run", "--restart", str(run), "--end-time", "0.0003"]) == 0
    assert (run / MARKER).is_file()
    assert run_cli(*QUICK, "--out", str(run), "--overwrite") == 0
