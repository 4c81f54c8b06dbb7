"""The per-gas-step gas CFL (coupling.csv, gas_cfl: max |u_g| dt_gas / dx of the interstitial
velocity) and its warning. Mass conservation puts the superficial velocity U_in in the
freeboard, where eps_f = 1, so the gas CFL is at least U_in dt_gas / dx. Above the range its
sub-iterations hold stable (0.5 with the default 2, 0.8 with 3: tests/gas/test_convective_stability.py),
where the control cannot cut the gas step further, the run warns once, naming the remedies."""

import logging

import numpy as np

from fluidbed import Case, Simulation


def test_the_gas_cfl_is_at_least_that_of_the_inlet_flow_and_warns_above_its_limit(caplog):
    case = Case.load("demo-2d", ["time.particle_substeps=40", "analysis.enabled=false", "time.gas_cfl_limit=0"])
    sim = Simulation(case)
    with caplog.at_level(logging.WARNING, logger="fluidbed"):
        sim.run(steps=3 * 40, progress=False)
    gas_step = case.time.time_step * 40
    inlet = case.gas.inlet_velocity * gas_step / (case.box_length[0] / case.cells[0])
    cfl = sim.coupling_diagnostics["gas_cfl"]
    assert len(cfl) == 3 and inlet > 0.7
    assert np.all(cfl >= inlet * (1 - 1e-9)), (cfl, inlet)
    assert caplog.text.count("gas CFL =") == 1 and "lower time.particle_substeps (now 40)" in caplog.text
    assert "raise gas.sub_iterations to 3" in caplog.text


def test_a_limit_beyond_the_stable_range_is_warned_of(caplog):
    with caplog.at_level(logging.WARNING, logger="fluidbed"):
        Simulation(Case.load("demo-2d", ["time.gas_cfl_limit=0.7", "analysis.enabled=false"]))
    assert "time.gas_cfl_limit = 0.7 is above the 0.5" in caplog.text and "raise gas.sub_iterations" in caplog.text
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="fluidbed"):
        Simulation(Case.load("demo-2d", ["time.gas_cfl_limit=0.7", "gas.sub_iterations=3", "analysis.enabled=false"]))
    assert "gas_cfl_limit" not in caplog.text


def test_the_default_gas_cfl_limit_is_the_range_the_sub_iterations_keep_stable():
    assert Case.load("demo-2d").time.gas_cfl_limit == 0.5  # 2 sub-iterations
    assert Case.load("demo-2d", ["gas.sub_iterations=3"]).time.gas_cfl_limit == 0.8
    assert abs(Case.load("demo-3d", ["gas.sub_iterations=3"]).time.gas_cfl_limit - 1.6 / 3) < 1e-12
    assert Case.load("demo-2d", ["gas.sub_iterations=3", "time.gas_cfl_limit=0.5"]).time.gas_cfl_limit == 0.5


def test_a_failure_after_a_fast_gas_names_the_gas_step_first():
    """160 particle steps per gas step, held fixed: the gas crosses several cells per step and
    the bed then blows apart. The particles' CFL is only the consequence, so the message names
    the gas step first, with the substeps to lower."""
    from fluidbed import RunFailure

    case = Case.load("demo-2d", ["time.particle_substeps=160", "analysis.enabled=false", "time.gas_cfl_limit=0"])
    sim = Simulation(case)
    try:
        sim.run(steps=160 * 30, progress=False)
    except RunFailure as failure:
        message = str(failure)
    else:
        raise AssertionError("the run went on")
    cause = message.split("likely cause: ", 1)[1]
    assert cause.startswith("the gas crossed up to ")
    assert "lower time.particle_substeps (now 160)" in cause
    assert float(cause.split()[5]) > 0.9  # the measured gas CFL it quotes


def test_the_gas_step_is_cut_to_hold_the_gas_cfl_and_the_run_goes_on():
    """The same 160 particle steps per gas step under the default time.gas_cfl_limit (0.5):
    after the first gas step (CFL above 8) the gas step is cut, every later gas CFL stays near
    the limit, and the run that blew up at a fixed gas step reaches its end. The particle step
    itself is unchanged."""
    case = Case.load("demo-2d", ["time.particle_substeps=160", "analysis.enabled=false"])
    sim = Simulation(case)
    sim.run(steps=160 * 30, progress=False)
    cfl = sim.coupling_diagnostics["gas_cfl"]
    gas_steps = np.diff(np.concatenate([[0], sim.coupling_diagnostics["step"]]))
    assert sim.step >= 160 * 30 and sim.time_step == case.time.time_step
    assert gas_steps[0] == 160 and cfl[0] > 1.0  # the case's gas step, too fast
    limit = case.time.gas_cfl_limit
    assert gas_steps[1:].max() < 160 and np.all(cfl[1:] < 1.2 * limit), cfl.max()
    # each cut scales the substeps by limit / CFL of the gas step before
    assert gas_steps[1] == int(160 * limit / cfl[0])


def test_a_restart_continues_the_cut_gas_step_bit_for_bit(tmp_path):
    """The cut gas step and its recovery count are in the checkpoint: a run stopped halfway and
    restarted ends where the uninterrupted one ends, bit for bit."""
    settings = ["time.particle_substeps=160", "analysis.enabled=false"]
    whole = Simulation(Case.load("demo-2d", settings), run_dir=tmp_path / "whole")
    whole.run(end_time=0.06, progress=False)
    half = Simulation(Case.load("demo-2d", settings), run_dir=tmp_path / "half")
    half.run(end_time=0.03, progress=False)
    assert 1 < half.coupling.substeps < 160  # stopped while the gas step is cut
    half.close()
    again = Simulation.restart(tmp_path / "half")
    assert again.coupling.substeps == half.coupling.substeps
    again.run(end_time=0.06, progress=False)
    assert again.step == whole.step
    order_a, order_b = np.argsort(again.particles.id), np.argsort(whole.particles.id)
    np.testing.assert_array_equal(np.asarray(again.particles.position)[order_a],
                                  np.asarray(whole.particles.position)[order_b])
    np.testing.assert_array_equal(np.asarray(again.coupling.gas.pressure), np.asarray(whole.coupling.gas.pressure))


def test_a_restart_takes_the_gas_step_settings_it_is_given(tmp_path):
    """Restarted with fewer substeps or without the control, the run takes them (the
    checkpoint's cut value never overrides them)."""
    settings = ["time.particle_substeps=160", "analysis.enabled=false"]
    half = Simulation(Case.load("demo-2d", settings), run_dir=tmp_path / "half")
    half.run(end_time=0.03, progress=False)
    cut = half.coupling.substeps
    assert 3 < cut < 160
    half.close()
    fixed = Simulation.restart(tmp_path / "half", overrides=["time.gas_cfl_limit=0"])
    assert fixed.coupling.substeps == 160
    fewer = Simulation.restart(tmp_path / "half", overrides=["time.particle_substeps=3"])
    assert fewer.coupling.substeps == 3
