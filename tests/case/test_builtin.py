"""The paper's cases (Tables 1-3) as built-in cases."""

import math

import pytest

from fluidbed import Case
from fluidbed.case import BUILTIN, PRINTED_PARTICLE_COUNT
from fluidbed.analysis.correlations import minimum_fluidization_velocity


@pytest.mark.parametrize("name", ["P3", "P4", "P5", "R1", "R2", "R3", "R4", "R5", "3D"])
def test_lattice_gives_the_printed_particle_count(name):
    assert Case.load(name).particle_count == PRINTED_PARTICLE_COUNT[name]


def test_r3_and_3d_counts():
    assert Case.load("R3").particle_count == 212_552
    assert Case.load("3D").particle_count == 34_645_976


@pytest.mark.parametrize("name", ["P1", "P2"])
def test_p1_p2_counts_follow_their_widths_not_the_print(name):
    case = Case.load(name)
    width_sites = math.floor(case.box_length[1] / case.lattice_spacing)
    assert case.particle_count == 326 * width_sites != PRINTED_PARTICLE_COUNT[name]


def test_table_1_and_derived_values():
    case = Case.load("R3")
    assert case.lattice_spacing == pytest.approx(2.297e-4, rel=1e-3)
    assert case.lattice_sites == [326, 652, 1]
    assert case.box_length[2] == pytest.approx(case.lattice_spacing)  # 2-D: one layer
    umf = minimum_fluidization_velocity(2.1e-4, 3300, 1.13, 1.77e-5)
    assert umf == pytest.approx(0.111, abs=5e-4)
    assert case.gas.inlet_velocity == pytest.approx(5 * umf)
    # k from dt = tau_col / 5 (Eq. 21)
    assert case.collision_time == pytest.approx(5 * case.time.time_step)


def test_every_builtin_loads_and_round_trips_through_toml(tmp_path):
    for name in BUILTIN:
        case = Case.load(name)
        path = tmp_path / f"{name}.toml"
        path.write_text(case.to_toml())
        again = Case.load(path)
        assert again.to_dict() == case.to_dict()


def test_shipped_case_files_match_the_builtins():
    from pathlib import Path
    folder = Path(__file__).resolve().parents[2] / "cases"
    for name in BUILTIN:
        assert (folder / f"{name}.toml").read_text() == Case.load(name).to_toml()
