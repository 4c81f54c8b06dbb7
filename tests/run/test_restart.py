"""Restarting from a checkpoint continues bit-for-bit like an uninterrupted run."""

import numpy as np
import pytest

from fluidbed import Case, Simulation
from fluidbed import _core


def shaken_bed(integrator, sort_interval=37):
    return Case.load("demo-2d", [f"time.integrator='{integrator}'", f"numerics.sort_interval={sort_interval}", "gas.enabled=false",
                                 "output.snapshot_interval=0", "output.checkpoint_interval=0"])


def by_id(sim, name):
    return sim.particles.sorted_by_id(name)


# Sorting at every build (the default) searches half the stencil; a restart's extra build, which
# must not reorder the particles, searches all of it.
@pytest.mark.parametrize("sort_interval", [1, 37])
@pytest.mark.parametrize("integrator", ["rk2", "verlet"])
def test_restart_is_bit_for_bit(tmp_path, integrator, sort_interval):
    case = shaken_bed(integrator, sort_interval)
    whole = Simulation(case, run_dir=tmp_path / "whole")
    whole.run(steps=400, progress=False)

    first = Simulation(case, run_dir=tmp_path / "split")
    first.run(steps=173, progress=False)
    first.close()
    second = Simulation.restart(tmp_path / "split")
    assert second.step == 173
    second.run(steps=227, progress=False)

    assert second.step == whole.step and second.time == whole.time
    for name in ("position", "velocity"):
        assert np.array_equal(by_id(second, name), by_id(whole, name))
    assert whole._core.sorts > 2  # the runs re-sorted particles along the way
    # the diagnostics file continues without a gap or a duplicate
    steps = np.loadtxt(tmp_path / "split" / "diagnostics.csv", delimiter=",", skiprows=1)[:, 0]
    assert np.array_equal(steps, np.arange(1, 401))
    whole.close()
    second.close()


def test_results_do_not_depend_on_thread_count():
    case = Case.load("demo-3d", ["gas.enabled=false"])  # 4,913 particles: the kernels run threaded
    threads = _core.max_threads()
    try:
        _core.set_threads(1)
        one = Simulation(case)
        one.run(steps=200, progress=False)
        _core.set_threads(2)
        two = Simulation(case)
        two.run(steps=200, progress=False)
    finally:
        _core.set_threads(threads)
    assert np.array_equal(by_id(one, "position"), by_id(two, "position"))


@pytest.mark.parametrize("settings", [[], ["gas.inlet_ramp_time=0.005"]], ids=["full-inlet", "across-the-ramp-end"])
def test_coupled_restart_is_bit_for_bit(tmp_path, settings):
    """With the gas phase: particles and gas continue exactly (gas state in the checkpoint),
    also from inside an inlet ramp to past its end (150 + 150 steps of 2.1e-5 s, the split at
    3.15 ms of its 5 ms)."""
    case = Case.load("demo-2d", ["output.snapshot_interval=0", "output.checkpoint_interval=0", "analysis.enabled=false",
                                 *settings])
    whole = Simulation(case, run_dir=tmp_path / "whole")
    whole.run(steps=300, progress=False)
    first = Simulation(case, run_dir=tmp_path / "split")
    first.run(steps=150, progress=False)
    first.close()
    second = Simulation.restart(tmp_path / "split")
    second.run(steps=150, progress=False)
    assert second.step == whole.step == 300
    for name in ("position", "velocity"):
        assert np.array_equal(by_id(second, name), by_id(whole, name))
    for c in range(2):
        assert np.array_equal(second.coupling.gas.superficial_velocity[c], whole.coupling.gas.superficial_velocity[c])
    assert np.array_equal(second.coupling.gas.pressure, whole.coupling.gas.pressure)
    whole.close()
    second.close()


def test_a_restart_refuses_another_time_step_and_takes_a_stiffer_spring(tmp_path):
    # The time of a step is step x dt: another dt would re-date the whole run, so it is refused
    # before any work, with the run's own value; a stiffer spring at the same dt is taken.
    from fluidbed.case import CaseError

    case = shaken_bed("verlet")
    first = Simulation(case, run_dir=tmp_path / "run")
    first.run(steps=50, progress=False)
    first.close()
    t, dt, k = first.time, first.time_step, case.particles.stiffness
    with pytest.raises(CaseError) as refused:
        Simulation.restart(tmp_path / "run", overrides=[f"time.time_step={dt / 2.5}"])
    assert "time.time_step" in str(refused.value) and repr(dt) in str(refused.value)
    stiffer = Simulation.restart(tmp_path / "run", overrides=[f"particles.stiffness={2.5 * k}"])
    assert stiffer.time == t and stiffer.case.particles.stiffness == 2.5 * k
    stiffer.run(steps=10, progress=False)
    assert stiffer.time == pytest.approx(t + 10 * dt, rel=1e-12)
    stiffer.close()
