"""The per-gas-step gas CFL (coupling.csv, gas_cfl: max |u_g| dt_gas / dx of the interstitial
velocity) and its warning. Mass conservation puts the superficial velocity U_in in the
freeboard, where eps_f = 1, so the gas CFL is at least U_in dt_gas / dx; above 0.7 the run warns
once, naming time.particle_substeps."""

import logging

import numpy as np

from fluidbed import Case, Simulation


def test_the_gas_cfl_is_at_least_that_of_the_inlet_flow_and_warns_above_its_limit(caplog):
    case = Case.load("demo-2d", ["time.particle_substeps=40", "analysis.enabled=false"])
    sim = Simulation(case)
    with caplog.at_level(logging.WARNING, logger="fluidbed"):
        sim.run(steps=3 * 40, progress=False)
    gas_step = case.time.time_step * 40
    inlet = case.gas.inlet_velocity * gas_step / (case.box_length[0] / case.cells[0])
    cfl = sim.coupling_diagnostics["gas_cfl"]
    assert len(cfl) == 3 and inlet > 0.7
    assert np.all(cfl >= inlet * (1 - 1e-9)), (cfl, inlet)
    assert caplog.text.count("gas CFL =") == 1 and "lower time.particle_substeps (now 40)" in caplog.text


def test_a_failure_after_a_fast_gas_names_the_gas_step_first():
    """160 particle steps per gas step: the gas crosses several cells per step and the bed then
    blows apart. The particles' CFL is only the consequence, so the message names the gas
    step first, with the substeps to lower."""
    from fluidbed import RunFailure

    case = Case.load("demo-2d", ["time.particle_substeps=160", "analysis.enabled=false"])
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
