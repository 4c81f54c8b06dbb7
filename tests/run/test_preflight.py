"""A run too large for the machine is refused before anything is allocated, with the estimate
and the machine's memory in the message."""

import pytest

from fluidbed import Case, CaseError, Simulation
from fluidbed.simulation import preflight as pf

GIB = 2**30


def _grid(cells, dimension):
    """A gas grid of 2.5e-4 m cells (just above d_p + force_range) and a thin bed."""
    length = [2.5e-4 * n for n in cells]
    return Case.from_dict({"domain": {"dimension": dimension, "length": length, "cells": cells,
                                      "periodic": [False, True, True]},
                           "particles": {"initial": {"height": 0.001}}})


def test_a_2000_cubed_grid_is_refused_on_this_machine():
    with pytest.raises(CaseError) as err:
        pf.preflight(_grid([2000, 2000, 2000], 3), 1000)
    available, installed = pf.machine_memory()
    message = str(err.value)
    assert err.value.key == "domain.cells" and err.value.value == [2000, 2000, 2000]
    assert "GiB available" in message and f"{installed / GIB:.3g} GiB installed" in message
    need = float(message.split("needs about ")[1].split(" GiB")[0])
    assert need * GIB > 2000**3 * 8 * 36  # at least the gas solver's own 36 fields


def test_a_20000_squared_grid_is_refused(monkeypatch):
    monkeypatch.setattr(pf, "machine_memory", lambda: (64 * GIB, 128 * GIB))
    with pytest.raises(CaseError, match="more than the 64 GiB available \\(128 GiB installed\\)") as err:
        pf.preflight(_grid([20000, 20000], 2), 1000)
    assert err.value.key == "domain.cells"


def test_too_many_particles_are_refused(monkeypatch):
    monkeypatch.setattr(pf, "machine_memory", lambda: (1 * GIB, 2 * GIB))
    case = Case.load("demo-3d")
    pf.preflight(case, 100_000)
    with pytest.raises(CaseError, match="10,000,000 particles") as err:
        pf.preflight(case, 10_000_000)
    assert err.value.key == "particles"


def test_the_paper_3d_case_is_estimated_above_what_it_was_measured_to_use():
    """Table 3: 34.6 million particles and 14.2 million cells. Measured: 257 B per particle in
    the core (gas samples included) and 15.8 GiB peak for the whole process; the estimate may
    exceed that, but not by so much that a machine which can run it refuses."""
    case = Case.load("3D")
    parts = pf.estimate_bytes(case, case.particle_count)
    assert parts["particles"] > case.particle_count * 257
    assert 15.8 * GIB < sum(parts.values()) < 1.4 * 15.8 * GIB


def test_a_huge_empty_box_is_refused_for_its_bins(monkeypatch):
    monkeypatch.setattr(pf, "machine_memory", lambda: (1024 * GIB, 1024 * GIB))
    case = Case.from_dict({"domain": {"dimension": 3, "length": [0.5, 0.5, 0.5], "cells": [10, 10, 10]},
                           "particles": {"initial": {"height": 0.001}}, "gas": {"enabled": False}})
    with pytest.raises(CaseError, match="neighbour-search bins") as err:
        pf.preflight(case, 1000)
    assert err.value.key == "domain.length"


@pytest.mark.parametrize("gas", [True, False])
def test_the_estimate_covers_what_the_core_allocates(gas):
    case = Case.load("demo-3d", [f"gas.enabled={str(gas).lower()}"])
    n = case.particle_count
    pf.preflight(case, n)  # a demo fits
    sim = Simulation(case)
    sim.run(steps=10, progress=False)
    core = n * (pf.DEM_BYTES_PER_PARTICLE + (pf.GAS_BYTES_PER_PARTICLE if gas else 0))
    core += pf.estimate_bytes(case, n)["domain.length"]  # the bins
    assert 0.6 * core <= sim.memory_bytes <= core  # covered, and not far above


@pytest.mark.parametrize("integrator", ["rk2", "verlet"])  # the midpoint rule keeps the springs' stages
def test_the_estimate_covers_a_settled_frictional_bed(integrator):
    rolling = 0.1  # friction and rolling resistance: both allowances
    case = Case.load("demo-3d", ["gas.enabled=false", "particles.friction=0.5", f"particles.rolling_friction={rolling}",
                                 f"time.integrator='{integrator}'"])
    n = case.particle_count
    sim = Simulation(case)
    sim.run(steps=1500, progress=False)  # settling: contacts everywhere
    assert sim._core.neighbor_entries > 4 * n
    stages = integrator == "rk2"
    core = n * (pf.DEM_BYTES_PER_PARTICLE + pf.FRICTION_CORE_BYTES_PER_PARTICLE
                + (pf.ROLLING_CORE_BYTES_PER_PARTICLE if rolling else 0)
                + (pf.FRICTION_STAGE_BYTES_PER_PARTICLE + pf.ROLLING_STAGE_BYTES_PER_PARTICLE if stages else 0))
    core += pf.estimate_bytes(case, n)["domain.length"]
    assert 0.6 * core <= sim.memory_bytes <= core
    assert sum(pf.estimate_bytes(case, n).values()) > core  # with Python's copies


def test_machine_memory_is_read():
    available, installed = pf.machine_memory()
    assert 0 < available <= installed


def test_on_several_ranks_a_node_needs_its_ranks_shares(monkeypatch):
    case = Case.load("3D")
    whole = sum(pf.estimate_bytes(case, case.particle_count).values())
    monkeypatch.setenv("OMPI_COMM_WORLD_LOCAL_SIZE", "4")  # 64 ranks, 4 on this node
    node = sum(pf.node_estimate(case, case.particle_count, 64).values())
    # four shares of a 64th of the particles (with the margin for ghosts and uneven blocks)
    assert node == pytest.approx(whole * 4 / 64 * pf.RANK_SHARE_MARGIN, rel=0.02)
    monkeypatch.delenv("OMPI_COMM_WORLD_LOCAL_SIZE")
    for name in pf.LOCAL_RANK_COUNT_VARIABLES:
        monkeypatch.delenv(name, raising=False)
    # without the launcher's word, every rank is counted on this node
    assert sum(pf.node_estimate(case, case.particle_count, 64).values()) == pytest.approx(
        whole * pf.RANK_SHARE_MARGIN, rel=0.02)


def test_with_the_split_a_node_counts_its_ranks_own_blocks(monkeypatch):
    """Given each rank's particles and the decomposition, a node's estimate is its heaviest
    ranks' own particles with the ghosts within one list reach of their cut faces, and their
    blocks: for Table 3 cut once laterally, a few per cent over one process, not 25 %."""
    from fluidbed import _core

    for name in pf.LOCAL_RANK_COUNT_VARIABLES:
        monkeypatch.delenv(name, raising=False)
    case = Case.load("3D")
    n = case.particle_count
    split = _core.Decomposition(list(case.cells), [1, 2, 1], list(case.periodic))
    p = case.particles
    reach = p.diameter + p.force_range + case.numerics.neighbor_skin * p.diameter
    ghosts = 1.0 + 2.0 * reach / (case.box_length[1] / 2)  # one cut: both faces of each block
    whole = pf.estimate_bytes(case, n)
    both = pf.node_estimate(case, n, 2, [n // 2, n - n // 2], split)
    assert both["particles"] == pytest.approx(whole["particles"] * ghosts, rel=1e-4)
    assert 1.0 < sum(both.values()) / sum(whole.values()) < 1.12
    monkeypatch.setenv("OMPI_COMM_WORLD_LOCAL_SIZE", "1")  # one rank per node: the heavier one
    heavier = pf.node_estimate(case, n, 2, [n // 4, n - n // 4], split)
    assert heavier["particles"] == pytest.approx(pf.estimate_bytes(case, 0.75 * n * ghosts)["particles"], rel=1e-4)
