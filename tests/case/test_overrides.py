"""Overrides given to Case.load (the CLI's --set) and to Case.with_overrides (the Python API)
give the same case: every value derived from an overridden key is derived again."""

import pytest

from fluidbed import Case


def _get(case: Case, dotted: str):
    table = case.to_dict()
    for part in dotted.split("."):
        table = table[part]
    return table


# (override, a derived key that follows it)
DERIVED = [
    ("particles.diameter=0.0003", "particles.force_range"),
    ("particles.diameter=0.0003", "time.time_step"),
    ("particles.diameter=0.0003", "particles.stiffness"),
    ("particles.diameter=0.0003", "gas.inlet_velocity"),
    ("particles.diameter=0.0003", "domain.thickness"),
    ("particles.initial.solid_fraction=0.3", "domain.thickness"),
    ("time.particle_cfl=0.05", "time.time_step"),
    ("time.velocity_scale=2.0", "time.time_step"),
    ("time.time_step=1e-5", "particles.stiffness"),
    ("time.collision_time_ratio=8.0", "particles.stiffness"),
    ("particles.density=2500.0", "particles.stiffness"),
    ("particles.density=2500.0", "gas.inlet_velocity"),
    ("gas.density=1.0", "gas.inlet_velocity"),
    ("gas.viscosity=2e-5", "gas.inlet_velocity"),
    ("gas.inlet_velocity_factor=3.0", "gas.inlet_velocity"),
    ("physics.gravity=5.0", "gas.inlet_velocity"),
    ("name='other'", "output.directory"),
]


CASES = [(name, override, derived) for name in ("demo-2d", "demo-3d") for override, derived in DERIVED
         if name == "demo-2d" or derived != "domain.thickness"]  # a 2-D key


@pytest.mark.parametrize("name, override, derived", CASES)
def test_with_overrides_derives_again_like_load(name, override, derived):
    base = Case.load(name)
    via_load = Case.load(name, [override])
    via_api = base.with_overrides([override])
    assert via_api.to_dict() == via_load.to_dict()
    assert _get(via_api, derived) != _get(base, derived)


def test_overrides_accumulate_like_one_list():
    one_list = Case.load("demo-2d", ["particles.diameter=0.0003", "time.particle_cfl=0.05"])
    in_steps = Case.load("demo-2d").with_overrides(["particles.diameter=0.0003"]).with_overrides(["time.particle_cfl=0.05"])
    assert in_steps.to_dict() == one_list.to_dict()


def test_an_explicit_value_stays_explicit():
    case = Case.load("demo-2d", ["particles.force_range=1e-5"]).with_overrides(["particles.diameter=0.0003"])
    assert case.particles.force_range == 1e-5


def test_relative_particle_file_follows_the_case_file(tmp_path):
    (tmp_path / "packing.npz").write_bytes(b"")
    path = tmp_path / "bed.toml"
    path.write_text(Case.load("demo-3d").to_toml())
    override = "particles.initial.kind='file'", "particles.initial.file='packing.npz'"
    assert (Case.load(path).with_overrides(override).particles.initial.file
            == Case.load(path, override).particles.initial.file == str((tmp_path / "packing.npz").resolve()))


def test_a_resolved_case_keeps_its_derived_values_explicit():
    resolved = Case.from_dict(Case.load("demo-3d").to_dict())
    case = resolved.with_overrides(["particles.diameter=0.0003"])
    assert case.time.time_step == resolved.time.time_step
    assert case.particles.force_range == resolved.particles.force_range
