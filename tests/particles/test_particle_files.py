"""Explicit particles (a file of [particles.initial] or Simulation(particles=...)) that cannot
be simulated are refused before any work, with one error naming the file, row or particle."""

import logging

import h5py
import numpy as np
import pytest

from fluidbed import Case, CaseError, Simulation
from fluidbed.cli import main
from fluidbed.simulation.initial import checked_particles, read_particle_file

FILE_KEY = "particles.initial.file"


@pytest.fixture
def case():
    return Case.load("demo-3d", ["gas.enabled=false"])  # 0.016 x 0.004 x 0.004 m, periodic y, z


def _apart(n=4):
    """n particles well apart inside the demo-3d box."""
    return np.column_stack([np.linspace(0.002, 0.012, n), np.full(n, 0.002), np.full(n, 0.002)])


def _refused_file(path, *words):
    with pytest.raises(CaseError) as err:
        read_particle_file(path)
    assert err.value.key == FILE_KEY and err.value.value == str(path)
    for word in words:
        assert word in str(err.value)


# --- files ------------------------------------------------------------------------------------
def test_every_suffix_the_case_accepts_can_be_read():
    from fluidbed.case.resolve import PARTICLE_FILE_SUFFIXES
    from fluidbed.simulation.initial import READERS

    assert set(READERS) == set(PARTICLE_FILE_SUFFIXES)


@pytest.mark.parametrize("name, words", [("bed.npz", "not an .npz archive"), ("bed.h5", "not an HDF5 file")])
def test_a_text_file_under_a_binary_suffix(tmp_path, name, words):
    path = tmp_path / name
    path.write_text("x,y,z\n0.001,0.002,0.002\n")
    _refused_file(path, words)


def test_npz_without_positions(tmp_path):
    path = tmp_path / "bed.npz"
    np.savez(path, velocity=np.zeros((2, 3)))
    _refused_file(path, "no 'position' array", "velocity")


def test_npz_of_strings(tmp_path):
    path = tmp_path / "bed.npz"
    np.savez(path, position=np.array([["a", "b", "c"]]))
    _refused_file(path, "'position' must hold numbers")


@pytest.mark.parametrize("text, words", [
    ("", ["is empty"]),
    ("x,y,z\n", ["header but no particle rows"]),
    ("x,y,z\n0.001,0.002,0.002\n0.003,abc,0.002\n", ["line 3, column 'y'", "'abc' is not a number"]),
    ("x,y,z\n0.001,0.002,0.002\n0.003,0.002\n", ["line 3 has 2 values, the header 3"]),
    ("a,b,c\n1,2,3\n", ["column 'a' is not one of x, y, z"]),
    ("x,y,diameter\n1,2,3\n", ["needs the columns x, y, z together"]),
    ("x,y,z,u\n0.001,0.002,0.002,1\n", ["needs the columns u, v, w together"]),
    ("x,y,z,x\n1,2,3,4\n", ["names a column twice"]),
])
def test_bad_csv(tmp_path, text, words):
    path = tmp_path / "bed.csv"
    path.write_text(text)
    _refused_file(path, *words)


def test_csv_that_is_not_utf8(tmp_path):
    path = tmp_path / "bed.csv"
    path.write_bytes(b"x,y,z\n0.001,\xff,0.002\n")
    _refused_file(path, "not UTF-8", "offset 12")


def test_csv_with_spaces_and_a_byte_order_mark_reads(tmp_path):
    path = tmp_path / "bed.csv"
    path.write_text("\ufeffx, y, z, diameter\n0.001, 0.002, 0.002, 2e-4\n\n")
    data = read_particle_file(path)
    assert data["position"].tolist() == [[0.001, 0.002, 0.002]] and data["diameter"].tolist() == [2e-4]


def test_h5_without_the_particles_group(tmp_path):
    path = tmp_path / "bed.h5"
    with h5py.File(path, "w") as f:
        f["position"] = _apart()
    _refused_file(path, "no 'particles' group")


def test_a_file_of_another_kind_is_refused_when_the_case_loads(tmp_path):
    path = tmp_path / "bed.txt"
    path.write_text("x,y,z\n")
    with pytest.raises(CaseError) as err:
        Case.load("demo-3d", ["particles.initial.kind='file'", f"particles.initial.file='{path}'"])
    assert err.value.key == FILE_KEY and ".npz, .csv, .h5" in str(err.value)


def test_the_cli_refuses_a_bad_file_in_one_line_and_leaves_no_run(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(logging.getLogger("fluidbed"), "handlers", [])  # the CLI adds its own
    packing = tmp_path / "bed.csv"
    packing.write_text("x,y,z\n0.001,0.002\n")
    out = tmp_path / "run"
    code = main(["run", "demo-3d", "--out", str(out), "--set", "particles.initial.kind='file'",
                 "--set", f"particles.initial.file='{packing}'"])
    err = capsys.readouterr().err
    assert code == 2 and "line 2 has 2 values" in err and err.count("\n") == 1
    assert not out.exists()


# --- arrays -----------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["position", "velocity", "diameter"])
@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_values_name_the_particle(case, name, bad):
    given = {"position": _apart(), "velocity": np.zeros((4, 3)), "diameter": np.full(4, 2.1e-4)}
    given[name] = given[name].copy()
    given[name][2] = bad
    with pytest.raises(CaseError) as err:
        checked_particles(case, given)
    assert err.value.key == f"particles.{name}[2]" and "finite" in str(err.value)


def test_a_non_positive_diameter_names_the_particle(case):
    with pytest.raises(CaseError, match="> 0") as err:
        checked_particles(case, {"position": _apart(), "diameter": [2e-4, 2e-4, 0.0, 2e-4]})
    assert err.value.key == "particles.diameter[2]"


def test_coincident_particles_are_refused_through_the_api(case):
    position = _apart()
    position[3] = position[1]
    with pytest.raises(CaseError) as err:
        Simulation(case, particles={"position": position})
    assert err.value.key == "particles.position[1]" and "particles.position[3]" in str(err.value)
    assert "0.5 (r_a + r_b)" in str(err.value)


def test_the_rule_is_half_the_contact_distance(case):
    d = case.particles.diameter
    position = _apart(2)
    position[1] = position[0] + [0.49 * d, 0.0, 0.0]
    with pytest.raises(CaseError):
        checked_particles(case, {"position": position})
    position[1] = position[0] + [0.51 * d, 0.0, 0.0]
    assert len(checked_particles(case, {"position": position})["position"]) == 2


def test_unequal_particles_use_their_own_radii(case):
    position = _apart(2)
    position[1] = position[0] + [3e-4, 0.0, 0.0]
    assert checked_particles(case, {"position": position, "diameter": [2e-4, 2e-4]})  # 3e-4 >= 2e-4
    with pytest.raises(CaseError):
        checked_particles(case, {"position": position, "diameter": [2e-4, 1e-3]})  # < 0.5 * 1.2e-3


def test_overlap_across_a_periodic_side_is_found_and_not_across_a_wall(case):
    L = case.box_length
    across_y = np.array([[0.004, 1e-5, 0.002], [0.004, L[1] - 1e-5, 0.002]])
    with pytest.raises(CaseError, match=r"particles.position\[1\]"):
        checked_particles(case, {"position": across_y})
    across_x = np.array([[1e-5, 0.002, 0.002], [L[0] - 1e-5, 0.002, 0.002]])  # x is walled
    assert len(checked_particles(case, {"position": across_x})["position"]) == 2


def test_the_first_offending_pair_is_reported(case):
    position = _apart(6)
    position[5] = position[4]
    position[3] = position[0]
    with pytest.raises(CaseError) as err:
        checked_particles(case, {"position": position})
    assert err.value.key == "particles.position[0]" and "particles.position[3]" in str(err.value)


def test_a_large_packing_is_checked_quickly(case):
    """A lattice of 96,000 particles passes; moving one onto a neighbour is caught."""
    s = 2.5e-4
    grid = np.stack(np.meshgrid(*(np.arange(n) for n in (60, 40, 40)), indexing="ij"), -1).reshape(-1, 3)
    big = Case.load("demo-3d", ["gas.enabled=false", "domain.length=[0.016, 0.01, 0.01]", "domain.cells=[40, 25, 25]"])
    position = (grid + 0.5) * s
    assert len(checked_particles(big, {"position": position})["position"]) == 96_000
    position[50_000] = position[50_001] + 1e-6
    with pytest.raises(CaseError, match=r"particles.position\[50000\]"):
        checked_particles(big, {"position": position})
