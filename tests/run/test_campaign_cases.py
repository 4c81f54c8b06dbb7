"""The campaign's case files (validation/cases/) differ from one another only where they say:
the width study (P1-P3) and the 3-D bed in their boxes alone, so that a difference in their
statistics comes from the width or the third direction; and the 3-D bed keeps Table 3's
particles and gas (the built-in 3D case) apart from its box, the inlet ramp and the stiffer
springs of the 2-D runs."""

from pathlib import Path

import pytest

from fluidbed.case import Case

CASES = Path(__file__).resolve().parents[2] / "validation" / "cases"
BOX_KEYS = {("domain", "dimension"), ("domain", "length"), ("domain", "cells"), ("domain", "thickness")}
RUN_KEYS = {("name",), ("description",), ("output", "directory")}


def differences(a: Case, b: Case) -> set:
    """The (section, key) pairs whose values differ between the two cases."""
    da, db = a.to_dict(), b.to_dict()
    found = set()
    for section in set(da) | set(db):
        va, vb = da.get(section), db.get(section)
        if isinstance(va, dict) or isinstance(vb, dict):
            va, vb = va or {}, vb or {}
            found |= {(section, k) for k in set(va) | set(vb) if va.get(k) != vb.get(k)}
        elif va != vb:
            found.add((section,))
    return found


@pytest.mark.parametrize("other", ["P2-4H0-ramp", "P3-4H0-ramp", "3D-slab-4H0-ramp"])
def test_the_width_study_and_the_3d_bed_differ_from_p1_in_the_box_alone(other):
    p1 = Case.load(str(CASES / "P1-4H0-ramp.toml"))
    assert differences(p1, Case.load(str(CASES / f"{other}.toml"))) <= BOX_KEYS | RUN_KEYS


def test_the_3d_bed_keeps_table_3_but_for_its_box_ramp_and_springs():
    slab = Case.load(str(CASES / "3D-slab-4H0-ramp.toml"))
    assert differences(Case.load("3D"), slab) == RUN_KEYS | {
        ("domain", "length"), ("domain", "cells"), ("gas", "inlet_ramp_time"),
        ("particles", "stiffness"), ("particles", "tangential_stiffness")}
    # Table 3's resolution: 384 cells over 0.15 m, here across 0.3 m tall and 0.0125 m wide
    assert [L / n for L, n in zip(slab.domain.length, slab.domain.cells)] == pytest.approx([0.15 / 384] * 3)
