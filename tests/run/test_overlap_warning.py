"""A run warns once when a contact compresses past half of numerics.max_overlap_ratio, before the
health check stops it there, and names the fix; the fix it names (a larger time.velocity_scale)
takes the compression back under the warning."""

import logging

from fluidbed import Case, Simulation


def thrown_at_the_wall(speed, *overrides):
    sim = Simulation(Case.load("demo-2d", ["analysis.enabled=false", "gas.enabled=false", *overrides]))
    sim.particles.velocity[0] = [-speed, 0.0, 0.0]  # the bottom row's first particle, at the wall
    return sim


def overlap_warnings(caplog):
    return [r.getMessage() for r in caplog.records if "compressed by" in r.getMessage()]


def test_soft_springs_warn_before_the_run_stops(caplog):
    # 0.9 m/s into the wall: CFL_p stays below 0.1, yet the soft spring lets the particle in by 0.3 d_p
    sim = thrown_at_the_wall(0.9)
    with caplog.at_level(logging.WARNING, logger="fluidbed"):
        sim.run(steps=200, progress=False)
    assert 0.25 < sim.diagnostics["max_overlap_ratio"].max() < 0.5
    assert sim.diagnostics["max_cfl"].max() < 0.1
    (message,) = overlap_warnings(caplog)  # once
    assert "numerics.max_overlap_ratio = 0.5" in message and "particles.stiffness" in message
    assert "time.velocity_scale" in message and "(now 1 m/s)" in message


def test_the_named_fix_removes_the_warning(caplog):
    sim = thrown_at_the_wall(0.9, "time.velocity_scale=3")
    with caplog.at_level(logging.WARNING, logger="fluidbed"):
        sim.run(steps=600, progress=False)
    # stiffer springs (k grows as 1 / dt^2): the compression falls roughly threefold
    assert sim.diagnostics["max_overlap_ratio"].max() < 0.15
    assert overlap_warnings(caplog) == []
