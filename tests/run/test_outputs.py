"""Run directory: resolved case, log, diagnostics, ParaView-readable snapshots, CLI."""

import xml.etree.ElementTree as ET

import h5py
import numpy as np
import pytest

from fluidbed import Case, CaseError, Simulation
from fluidbed.cli import main
from fluidbed.io import read_diagnostics, read_snapshot


def test_cli_run_writes_a_complete_run_directory(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "demo-2d", "--out", str(out), "--steps", "120",
                 "--set", "output.snapshot_interval=0.001"]) == 0
    for name in ("case.toml", "log.txt", "diagnostics.csv", "snapshots.xdmf"):
        assert (out / name).is_file()
    assert Case.load(out / "case.toml").to_dict() == Case.load("demo-2d", ["output.snapshot_interval=0.001"]).to_dict()
    diag = read_diagnostics(out / "diagnostics.csv")
    assert np.array_equal(diag["step"], np.arange(1, 121))
    assert np.all(np.diff(diag["time"]) > 0)
    log = (out / "log.txt").read_text()
    assert "stiffness" in log and "time step" in log
    # XDMF references datasets that exist, with matching sizes
    root = ET.parse(out / "snapshots.xdmf").getroot()
    items = [i for i in root.findall(".//DataItem") if i.attrib.get("Format") == "HDF"]
    assert len(items) >= 3
    assert any("/paraview/volume_fraction" in i.text for i in items)  # gas fields beside the particles
    for item in items:
        file, dataset = item.text.split(":")
        with h5py.File(out / file) as f:
            shape = f[dataset].shape
        assert " ".join(map(str, shape)) == item.attrib["Dimensions"]
    snap = read_snapshot(sorted((out / "snapshots").glob("*.h5"))[-1])
    assert snap["step"] == 120 and snap["particles"]["position"].shape == (1066, 3)
    # on-the-fly analyses ran, and the report builds from the run directory
    assert (out / "analysis" / "bed_height.csv").is_file()
    assert main(["report", str(out)]) == 0
    assert (out / "report" / "index.html").is_file()


def test_cli_refuses_to_overwrite_and_restarts(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "demo-2d", "--out", str(out), "--steps", "50"]) == 0
    assert main(["run", "demo-2d", "--out", str(out), "--steps", "50"]) == 2
    assert "already holds a run" in capsys.readouterr().err
    assert main(["run", "--restart", str(out), "--steps", "30"]) == 0
    assert read_diagnostics(out / "diagnostics.csv")["step"][-1] == 80


def test_cli_reports_bad_input_without_writing(tmp_path, capsys):
    out = tmp_path / "never"
    assert main(["run", "demo-2d", "--out", str(out), "--set", "particles.restitution=2"]) == 2
    assert "particles.restitution = 2" in capsys.readouterr().err
    assert not out.exists()


def test_cases_command_lists_paper_cases(capsys):
    assert main(["cases"]) == 0
    text = capsys.readouterr().out
    assert "R3" in text and "212,552" in text and "34,645,976" in text


@pytest.mark.parametrize("suffix", [".npz", ".csv", ".h5"])
def test_explicit_particles_from_a_file(tmp_path, suffix):
    case = Case.load("demo-3d")
    rng = np.random.default_rng(1)
    n = 50
    pos = np.column_stack([rng.uniform(0.001, 0.007, n), rng.uniform(0, 0.004, (n, 2))])
    vel = rng.normal(0, 0.01, (n, 3))
    dia = rng.uniform(1.5e-4, 2.1e-4, n)
    path = tmp_path / f"packing{suffix}"
    if suffix == ".npz":
        np.savez(path, position=pos, velocity=vel, diameter=dia)
    elif suffix == ".csv":
        rows = ["x,y,z,u,v,w,diameter"] + [",".join(f"{v:.17g}" for v in (*p, *u, d)) for p, u, d in zip(pos, vel, dia)]
        path.write_text("\n".join(rows) + "\n")
    else:
        with h5py.File(path, "w") as f:
            g = f.create_group("particles")
            g["position"], g["velocity"], g["diameter"] = pos, vel, dia
    case = Case.load("demo-3d", ["particles.initial.kind='file'", f"particles.initial.file='{path}'", "gas.enabled=false"])
    sim = Simulation(case)
    assert sim.particles.count == n
    assert np.allclose(sim.particles.sorted_by_id("position"), pos, rtol=0, atol=0)
    assert np.allclose(np.sort(sim.particles.diameter), np.sort(dia))


def test_explicit_particles_outside_the_box_are_refused():
    with pytest.raises(CaseError, match=r"particles.position\[1\]"):
        Simulation(Case.load("demo-3d"), particles={"position": [[0.001, 0.001, 0.001], [0.02, 0.001, 0.001]]})


def test_python_api_runs_to_end_time():
    sim = Simulation(Case.load("demo-2d"))
    sim.run(end_time=0.002, progress=False)
    assert sim.time == pytest.approx(0.002, abs=sim.step_unit * sim.time_step)  # whole gas steps
    assert sim.particles.position.shape == (1066, 3) and sim.particles.velocity.shape == (1066, 3)
    # zero-copy views: writing through numpy changes the core's state
    sim.particles.velocity[:, 1] = 0.0
    assert sim.kinetic_energy() == pytest.approx(0.5 * np.sum(sim.particles.mass * sim.particles.velocity[:, 0] ** 2))
    assert set(sim.diagnostics) >= {"time", "kinetic_energy", "max_overlap_ratio", "max_cfl"}
