"""Bad input stops before any work with one error naming the key, the value and the rule."""

import pytest

from fluidbed import Case, CaseError

GOOD = {"name": "ok", "domain": {"dimension": 2, "length": [0.012, 0.0096], "cells": [30, 24]},
        "particles": {"initial": {"height": 0.006}}}


def with_(path, value):
    import copy
    data = copy.deepcopy(GOOD)
    keys = path.split(".")
    table = data
    for k in keys[:-1]:
        table = table.setdefault(k, {})
    table[keys[-1]] = value
    return data


def test_the_reference_case_loads():
    assert Case.from_dict(GOOD).particle_count > 0


@pytest.mark.parametrize("path, value, key, words", [
    ("particles.colour", "red", "particles.colour", "unknown key"),
    ("solver.kind", 1, "solver", "unknown section"),
    ("particles.diameter", "big", "particles.diameter", "finite number"),
    ("particles.diameter", True, "particles.diameter", "finite number"),
    ("domain.cells", [30.5, 24], "domain.cells[0]", "integer"),
    ("domain.periodic", [False, 1, True], "domain.periodic[1]", "true or false"),
    ("particles.diameter", -1e-4, "particles.diameter", "> 0"),
    ("gas.viscosity", 0.0, "gas.viscosity", "> 0"),
    ("domain.length", [0.012, -0.01], "domain.length[1]", "> 0"),
    ("domain.length", [0.012, 0.01, 0.01], "domain.length", "2 values"),
    ("domain.cells", [0, 24], "domain.cells[0]", ">= 1"),
    ("particles.restitution", 1.0, "particles.restitution", "(0, 1)"),
    ("particles.restitution", 0.0, "particles.restitution", "(0, 1)"),
    ("particles.initial.height", 0.02, "particles.initial.height", "(0, Lx"),
    ("domain.cells", [100, 24], "domain.cells", "smaller than the largest d_p + force_range"),
    ("particles.initial.solid_fraction", 0.6, "particles.initial.solid_fraction", "pi/6"),
    ("domain.periodic", [True, True, True], "domain.periodic[0]", "cannot be periodic"),
    ("domain.thickness", 1.5e-4, "domain.thickness", "own periodic image"),
    ("time.integrator", "euler", "time.integrator", "'rk2' or 'verlet'"),
    ("time.time_step", -1.0, "time.time_step", "> 0"),
    ("particles.initial.kind", "poisson", "particles.initial.kind", "'lattice', 'random' or 'file'"),
    ("particles.initial.kind", "file", "particles.initial.file", "existing"),
    ("numerics.sort_interval", 0, "numerics.sort_interval", ">= 1"),
    ("domain.dimension", 4, "domain.dimension", "2 or 3"),
])
def test_bad_value_names_key_value_and_rule(path, value, key, words):
    with pytest.raises(CaseError) as err:
        Case.from_dict(with_(path, value))
    assert err.value.key == key
    assert words in str(err.value)
    assert repr(err.value.value)[:6] in str(err.value) or str(err.value.value)[:6] in str(err.value)


def test_unknown_case_name_lists_the_builtins():
    with pytest.raises(CaseError, match="R3"):
        Case.load("no-such-case")


def test_bad_toml_file(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[domain\nlength = 1")
    with pytest.raises(CaseError, match="not valid TOML"):
        Case.load(path)


def test_override_of_unknown_key_is_refused():
    with pytest.raises(CaseError, match="unknown key"):
        Case.load("demo-2d", ["particles.colour=1"])


def test_override_parses_toml_values():
    case = Case.load("demo-2d", ["particles.restitution=0.8", "time.integrator=verlet", "domain.cells=[24, 20]"])
    assert case.particles.restitution == 0.8
    assert case.time.integrator == "verlet"
    assert case.cells == [24, 20, 1]
