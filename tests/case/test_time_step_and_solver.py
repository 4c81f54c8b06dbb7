"""Settings that can only fail once the run is under way are refused when the case is loaded:
a time step too long for the given stiffness, an FFT pressure solver in a walled box."""

import math

import pytest

from fluidbed import Case, CaseError

D, RHO, K = 2.1e-4, 3300.0, 3.0
TAU_COL = 2.0 * math.sqrt(0.5 * math.pi / 6 * RHO * D**3 / K)  # Eq. 21, two particles


def _case(**sections):
    data = {"name": "t", "domain": {"dimension": 2, "length": [0.012, 0.0096], "cells": [30, 24]},
            "particles": {"diameter": D, "density": RHO, "initial": {"height": 0.006}}}
    for section, values in sections.items():
        data.setdefault(section, {}).update(values)
    return Case.from_dict(data)


@pytest.mark.parametrize("steps_per_collision", [1 / 75, 0.5, 2.9])
def test_a_step_too_long_for_the_given_stiffness_is_refused(steps_per_collision):
    dt = TAU_COL / steps_per_collision
    with pytest.raises(CaseError) as err:
        _case(particles={"diameter": D, "density": RHO, "stiffness": K, "initial": {"height": 0.006}},
              time={"time_step": dt})
    assert err.value.key == "time.time_step" and err.value.value == dt
    assert "tau_col / 3 " in str(err.value) and "Eq. 21" in str(err.value)


def test_the_shortest_accepted_collision_is_three_steps():
    case = _case(particles={"stiffness": K}, time={"time_step": TAU_COL / 3})
    assert case.collision_time / case.time.time_step == pytest.approx(3.0)


def test_a_derived_step_too_long_for_a_stiff_spring_says_so():
    with pytest.raises(CaseError, match="derived from time.particle_cfl") as err:
        _case(particles={"stiffness": 1e4})
    assert err.value.key == "time.time_step"


def test_a_given_step_with_the_derived_stiffness_is_accepted():
    case = _case(time={"time_step": 1e-3})
    assert case.collision_time == pytest.approx(5 * 1e-3)  # collision_time_ratio = 5


def test_a_collision_time_ratio_below_three_is_refused():
    with pytest.raises(CaseError) as err:
        _case(time={"collision_time_ratio": 2.0})
    assert err.value.key == "time.collision_time_ratio"


@pytest.mark.parametrize("periodic", [[False, False, True], [False, True, False]])
def test_fft_needs_periodic_lateral_sides(periodic):
    with pytest.raises(CaseError) as err:
        Case.from_dict({"domain": {"dimension": 3, "length": [0.016, 0.004, 0.004], "cells": [40, 10, 10],
                                   "periodic": periodic},
                        "particles": {"initial": {"height": 0.004}}, "gas": {"pressure_solver": "fft"}})
    axis = periodic.index(False, 1)
    assert err.value.key == "gas.pressure_solver" and f"domain.periodic[{axis}] is false" in str(err.value)


def test_fft_accepts_a_walled_side_one_cell_wide_and_auto_accepts_walls():
    base = {"domain": {"dimension": 3, "length": [0.016, 0.004, 0.0004], "cells": [40, 10, 1],
                       "periodic": [False, True, False]}, "particles": {"initial": {"height": 0.004}}}
    assert Case.from_dict({**base, "gas": {"pressure_solver": "fft"}}).gas.pressure_solver == "fft"
    walled = {**base, "domain": {**base["domain"], "length": [0.016, 0.004, 0.004], "cells": [40, 10, 10]}}
    assert Case.from_dict({**walled, "gas": {"pressure_solver": "auto"}}).gas.pressure_solver == "auto"
