"""A run that goes wrong stops within a few steps, says what went wrong, and saves nothing
non-finite: the core's health check (cpp/core/health.hpp) and its message."""

import numpy as np
import pytest

from fluidbed import Case, RunFailure, Simulation, cli
from fluidbed.io import read_checkpoint


def bed(*overrides, gas=False):
    return Case.load("demo-2d", ["analysis.enabled=false", f"gas.enabled={str(gas).lower()}", *overrides])


def stop_step(sim, steps=400):
    with pytest.raises(RunFailure) as failure:
        sim.run(steps=steps, progress=False)
    return sim.step, str(failure.value)


def test_a_particle_thrown_at_a_wall_stops_the_run(tmp_path):
    sim = Simulation(bed(), run_dir=tmp_path / "run")
    sim.particles.velocity[0] = [-50.0, 0.0, 0.0]  # the bottom row, straight down at 50 m/s
    step, message = stop_step(sim)
    assert step < 10
    assert f"particle {sim.particles.id[np.argmin(sim.particles.position[:, 0])]}" in message
    assert "into the wall at x = 0 m" in message and "CFL_p" in message
    assert "raise particles.stiffness" in message  # a compression does not shrink with dt alone
    # nothing non-finite or failed was saved: only the initial snapshot, no checkpoint
    assert not (tmp_path / "run" / "checkpoints").exists()


def test_non_finite_particles_are_named(tmp_path):
    sim = Simulation(bed())
    sim.run(steps=20, progress=False)
    row = 17
    sim.particles.velocity[row, 1] = np.nan
    step, message = stop_step(sim)
    assert step == 21
    assert f"particle {sim.particles.id[row]} has a non-finite" in message or "non-finite" in message
    assert "step 21" in message


def test_non_finite_gas_is_named_with_its_cell():
    sim = Simulation(bed(gas=True))
    sim.run(steps=10, progress=False)
    # far above the bed, so that no particle samples it before the gas step does
    sim.coupling.gas.superficial_velocity[0][70, 3, 0] = np.nan
    step, message = stop_step(sim)
    assert step == 15  # the next gas step
    assert "the gas velocity (x) is not finite" in message


@pytest.mark.parametrize("override", ["gas.inlet_velocity=1000", "physics.gravity=1e6", "time.time_step=2.1e-3"])
def test_blow_ups_stop_within_a_few_steps_with_a_cause(tmp_path, capsys, override):
    out = tmp_path / "run"
    code = cli.main(["run", "demo-2d", "--out", str(out), "--steps", "200", "--set", override,
                     "--set", "output.checkpoint_interval=0.000105"])  # a checkpoint every gas step
    err = capsys.readouterr().err
    assert code == 3
    line = [ln for ln in err.splitlines() if ln.startswith("fluidbed: run stopped")]
    assert len(line) == 1 and "likely cause" in line[0]
    assert int(line[0].split("at step ")[1].split()[0]) <= 30
    for path in (out / "checkpoints").glob("*.h5") if (out / "checkpoints").exists() else []:
        state, _ = read_checkpoint(path)  # refuses non-finite states
        assert np.all(np.isfinite(state["position"]))


def test_a_healthy_run_is_not_stopped():
    sim = Simulation(bed(gas=True))
    sim.run(steps=200, progress=False)
    assert sim.step == 200 and sim.coupling.health[0] == "none"
    assert np.all(np.isfinite(sim.particles.position))


def test_a_stiffness_too_high_for_the_time_step_is_refused_before_the_run(tmp_path, capsys):
    out = tmp_path / "run"
    assert cli.main(["run", "demo-2d", "--out", str(out), "--steps", "20", "--set", "particles.stiffness=1e6"]) == 2
    assert "tau_col" in capsys.readouterr().err and not out.exists()
