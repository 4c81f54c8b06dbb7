"""The analysis hooks on a fake simulation with synthetic fields."""

import numpy as np
import pytest

from fluidbed.analysis import storage
from fluidbed.analysis.hooks import (BedHeightHook, BubbleHook, ProfileStatisticsHook,
                                     ResidenceTimeHook, standard_hooks)
from fluidbed.analysis.residence_time import residence_times
from fluidbed.analysis.tracking import rise_velocities, tracks_from_arrays
from fluidbed.simulation.hooks import Hook

import fake_run


def drive(sim, grid, hooks, calls=16, dt=0.01):
    rng = np.random.default_rng(1)
    for h in hooks:
        assert isinstance(h, Hook)
        h.start(sim)
    for _ in range(calls):
        for h in hooks:
            h(sim)
        fake_run.advance(sim, grid, dt, rng)
    for h in hooks:
        h.finish(sim)


def test_hooks_write_their_results(tmp_path):
    sim, grid = fake_run.fake_sim(tmp_path)
    hooks = [BedHeightHook(1), ProfileStatisticsHook(1), ResidenceTimeHook(1, tracers_per_call=30),
             BubbleHook(1)]
    drive(sim, grid, hooks)
    folder = tmp_path / storage.ANALYSIS_FOLDER
    bh = storage.read_csv(folder / storage.BED_HEIGHT_FILE)
    assert len(bh["time"]) == 16
    np.testing.assert_allclose(bh["bed_height"], 0.99 * fake_run.BED, rtol=0.03)

    prof = np.load(folder / storage.PROFILES_FILE)
    x = prof["gas_height"]
    np.testing.assert_allclose(prof["gas_volume_fraction_mean"][x > fake_run.BED], 1.0)
    np.testing.assert_allclose(prof["gas_gas_velocity_mean"][:, 0], fake_run.GAS_SPEED)
    assert prof["particle_particle_count"].sum() == 16 * 2000
    np.testing.assert_allclose(prof["particle_particle_velocity_rms"][:20, 0], 0.05, rtol=0.2)

    tr = dict(np.load(folder / storage.TRACERS_FILE))
    t, eps_path = residence_times(tr, 0.03)
    np.testing.assert_allclose(t, 0.03 / fake_run.GAS_SPEED, rtol=1e-5)
    assert np.all((eps_path > fake_run.DENSE - 1e-6) & (eps_path < 1.0))

    b = np.load(folder / storage.BUBBLES_FILE)
    assert len(b["time"]) == 16 and np.all(b["track"] == 0)  # one bubble, one track
    np.testing.assert_allclose(b["equivalent_diameter"], 0.006, rtol=0.02)
    tracks = tracks_from_arrays(np.load(folder / storage.TRACKS_FILE))
    rv = rise_velocities(tracks, grid)
    assert abs(np.median(rv["rise_velocity"]) - fake_run.RISE) < 0.05 * fake_run.RISE
    assert (folder / storage.EVENTS_FILE).exists()


def test_particle_only_run(tmp_path):
    sim, grid = fake_run.fake_sim(tmp_path, with_gas=False)
    drive(sim, grid, standard_hooks(every_steps=1), calls=4)
    folder = tmp_path / storage.ANALYSIS_FOLDER
    assert (folder / storage.BED_HEIGHT_FILE).exists()
    prof = np.load(folder / storage.PROFILES_FILE)
    assert "gas_height" not in prof and "particle_height" in prof
    assert not (folder / storage.TRACERS_FILE).exists()
    assert not (folder / storage.BUBBLES_FILE).exists()


def test_bad_trigger():
    with pytest.raises(ValueError, match="every_steps"):
        BedHeightHook(0)


def test_tracers_are_emitted_from_the_statistics_start(tmp_path):
    """The tracers' budget goes to the statistics: none is emitted before start_time, and the
    residence times taken from it keep only those emitted after it."""
    sim, grid = fake_run.fake_sim(tmp_path)
    start = 0.055  # between the 6th and 7th of 30 calls 0.01 s apart
    hook = [h for h in standard_hooks(every_steps=1, start_time=start) if isinstance(h, ResidenceTimeHook)]
    drive(sim, grid, hook, calls=30)
    tr = dict(np.load(tmp_path / storage.ANALYSIS_FOLDER / storage.TRACERS_FILE))
    emitted = tr["emission_time"]
    assert len(emitted) == 24 * hook[0].tracers_per_call and emitted.min() >= start
    t, _ = residence_times(tr, 0.03, emitted_after=0.125)  # arrived 0.1 s after their emission
    assert 0 < len(t) < len(residence_times(tr, 0.03)[0])
    np.testing.assert_allclose(t, 0.03 / fake_run.GAS_SPEED, rtol=1e-5)


def test_a_kept_tracer_hook_from_before_the_start_time_emits_from_zero(tmp_path):
    """A hook pickled before it had a start time (a checkpoint's) goes on emitting as it did."""
    import pickle

    state = dict(ResidenceTimeHook(1, start_time=1.0).__dict__)
    del state["start_time"]
    old = ResidenceTimeHook.__new__(ResidenceTimeHook)
    old.__dict__.update(state)  # as the older build pickled it
    assert pickle.loads(pickle.dumps(old)).start_time == 0.0


def test_a_long_run_spreads_its_tracers_over_its_statistics(tmp_path):
    """50,000 tracers at 20 per call last 2,500 calls: a run with more calls from its statistics'
    start to its end releases fewer per call, so that they span the whole window."""
    from fluidbed import Case, Simulation
    from fluidbed.analysis.hooks import spread_tracers

    assert spread_tracers(2500) == 20 and spread_tracers(100) == 20 and spread_tracers(10 ** 7) == 1
    case = Case.load("demo-2d", ["time.end_time=8.0", "analysis.start_time=1.0", "analysis.every_steps=50"])
    sim = Simulation(case, run_dir=tmp_path / "run")
    hook = next(h for h in sim._analysis if isinstance(h, ResidenceTimeHook))
    calls = (8.0 - 1.0) / (50 * case.time.time_step)  # 6,667 calls
    assert hook.tracers_per_call == 50_000 // int(calls) == 7
    assert hook.tracers_per_call * calls <= 50_000 < (hook.tracers_per_call + 1) * calls
