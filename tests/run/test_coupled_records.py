"""The per-gas-step records of a coupled run (coupling.csv) are computed in the core, inside its
loop over gas steps (cpp/solver/coupled_record.hpp). Each must equal the value computed here,
independently, from the arrays the run exposes: numpy's order statistic for the bed height, the
cell rows of the pressure, the cell-centred gas velocity."""

import numpy as np
import pytest

from fluidbed import Case, Simulation
from fluidbed.analysis.bed_height import DEFAULT_FRACTION

from threaded_bed import kept_thread_count, shaken, threaded_bed


def independent_record(sim) -> dict:
    case, gas = sim.case, sim.coupling.gas
    p, eps = np.asarray(gas.pressure), np.asarray(gas.volume_fraction)
    dx = np.asarray(case.box_length) / np.asarray(case.cells)
    x = np.asarray(sim.particles.position)[:, 0]
    height = float(np.quantile(x, DEFAULT_FRACTION, method="inverted_cdf"))
    below = (np.arange(case.cells[0]) + 0.5) * dx[0] < height
    u = gas.cell_velocity()
    radius = np.asarray(sim.particles.radius)
    mass = case.particles.density * 4.0 / 3.0 * np.pi * radius**3
    v = np.asarray(sim.particles.velocity)
    area = case.box_length[1] * case.box_length[2]
    head = case.gas.density * case.physics.gravity * (case.box_length[0] - dx[0])
    return {
        "pressure_drop": p[0].mean() - p[-1].mean() - head,
        "bed_weight": (case.particles.density - case.gas.density) * case.physics.gravity
                      * np.sum(4.0 / 3.0 * np.pi * radius**3) / area,
        "bed_height": height,
        "bed_volume_fraction": eps[below].mean(),
        "gas_kinetic_energy": 0.5 * case.gas.density * np.sum(eps[..., None] * u**2) * np.prod(dx),
        "particle_kinetic_energy": 0.5 * np.sum(mass * np.sum(v**2, axis=1)),
        "gas_cfl": float(np.max(np.abs(u.reshape(-1, 3)).max(axis=0) * sim.coupling.gas_time_step / dx)),
    }


@pytest.mark.parametrize("name", ["demo-2d", "bidisperse-3d"])
def test_the_records_equal_the_values_computed_from_the_arrays(name):
    sim = Simulation(Case.load(name, ["analysis.enabled=false"]))
    sim.run(steps=40 * sim.coupling.substeps, progress=False)
    recorded = {k: v[-1] for k, v in sim.coupling_diagnostics.items()}
    assert recorded["step"] == sim.step and recorded["time"] == sim.time
    expected = independent_record(sim)
    for key, value in expected.items():
        assert recorded[key] == pytest.approx(value, rel=1e-12, abs=1e-12 * abs(expected["pressure_drop"])), key
    assert recorded["bed_height"] == expected["bed_height"]  # an order statistic: exact
    # the state's record, measured again without stepping, is the last gas step's
    assert sim.coupling_diagnostics_now() == pytest.approx(recorded, rel=1e-15)
    # the bed is fluidized, so every record is a live quantity, not a constant
    series = sim.coupling_diagnostics
    for key in ("pressure_drop", "bed_height", "gas_kinetic_energy", "particle_kinetic_energy", "exchange_x"):
        assert np.ptp(series[key]) > 0, key


def test_one_record_per_gas_step_in_chunks_of_any_size():
    """The core loops over gas steps between the run's events: the records (and the state) are
    those of one gas step per call, whatever the chunk."""
    runs = []
    for chunk in (None, 1):
        sim = Simulation(Case.load("demo-2d", ["analysis.enabled=false"]))
        if chunk:
            sim._chunk = chunk  # the clock-chosen chunk pinned: one gas step per core call
            sim._adapt_chunk = lambda *args: None
        sim.run(steps=30 * sim.coupling.substeps, progress=False)
        runs.append(sim)
    a, b = (r.coupling_diagnostics for r in runs)
    assert len(a["step"]) == len(b["step"]) == 30
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)


def test_the_records_do_not_depend_on_thread_count():
    records = []
    with kept_thread_count():
        for threads in (1, 2):
            case = threaded_bed(threads)
            sim = Simulation(case, particles=shaken(case))
            sim.run(steps=30, progress=False)
            records.append(sim.coupling_diagnostics)
    for key, values in records[0].items():
        # the particles' kinetic energy is an OpenMP sum, whose order follows the threads
        np.testing.assert_allclose(records[1][key], values, rtol=1e-13, err_msg=key)
        if key not in ("particle_kinetic_energy",):
            np.testing.assert_array_equal(records[1][key], values, err_msg=key)
