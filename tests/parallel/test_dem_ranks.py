"""Particles on several ranks (no gas): the same shaken bed on 2, 3 and 4 ranks, frictionless
or frictional, ends bit for bit where it ends on one, after 200 steps in which particles cross periodic seams, seams
between blocks and corners where two cuts meet, and collide across them; no particle is lost
or duplicated (dem_ranks.py runs the ranks)."""

import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fluidbed import _core

MPIRUN = shutil.which("mpirun")
pytestmark = pytest.mark.skipif(MPIRUN is None or not getattr(_core, "with_mpi", False),
                                reason="no MPI: the core was built without it, or mpirun is missing")
SCRIPT = Path(__file__).with_name("dem_ranks.py")
STEPS = 200


def one_rank(case_name, integrator, overrides):
    sys.path.insert(0, str(SCRIPT.parent))
    try:
        from dem_ranks import owned_state, shaken_bed
    finally:
        sys.path.pop(0)
    from fluidbed.simulation.simulation import _make_core

    case, init = shaken_bed(case_name, integrator, overrides)
    core = _make_core(case, init)
    core.advance(STEPS)
    state = owned_state(core)
    order = np.argsort(state["id"])
    return case, init, {k: v[order] for k, v in state.items()}, core


# A low box, so that the bed spans the seams of the vertical's three blocks (and the top one
# starts empty).
LOW_BOX = ["domain.length=[0.009, 0.0096]", "domain.cells=[24, 24]", "particles.initial.height=0.005"]


@pytest.mark.parametrize("ranks, case_name, integrator, blocks, overrides", [
    (2, "demo-2d", "verlet", "1x2x1", []),  # two seams between the same two ranks (one periodic)
    (3, "demo-2d", "rk2", "1x3x1", []),     # uneven blocks around the periodic direction
    (3, "demo-2d", "verlet", "3x1x1", LOW_BOX),  # across the walled vertical
    (4, "demo-3d", "verlet", "1x2x2", []),  # corners where two periodic cuts meet
    (3, "demo-3d", "rk2", "auto", []),
    # frictional contacts: spins refreshed in the ghosts, springs handed on with the particles
    (2, "demo-2d", "verlet", "1x2x1", ["particles.friction=0.4"]),
    (3, "demo-2d", "rk2", "3x1x1", [*LOW_BOX, "particles.friction=0.4", "particles.wall_friction=0.2"]),
    (3, "demo-3d", "verlet", "auto", ["particles.friction=0.3", "particles.rolling_friction=0.05"]),
    (4, "demo-3d", "rk2", "1x2x2", ["particles.friction=0.3"]),  # springs to the corners in two hops
    (2, "demo-2d", "rk2", "1x2x1", ["particles.friction=0.3"]),  # a wall contact that begins at the midpoint
])
def test_particles_bit_for_bit_on_several_ranks(tmp_path, ranks, case_name, integrator, blocks, overrides):
    pytest.importorskip("mpi4py")
    out = tmp_path / "ranks.npz"
    args = [MPIRUN, "--allow-run-as-root", "--oversubscribe", "-x", "OMP_NUM_THREADS=1", "-np", str(ranks), sys.executable, str(SCRIPT),
            case_name, integrator, str(STEPS), blocks, str(out), *overrides]
    done = subprocess.run(args, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    case, init, reference, core = one_rank(case_name, integrator, overrides)
    got = np.load(out)
    np.testing.assert_array_equal(got["id"], np.arange(len(init["position"])))  # none lost, none twice
    np.testing.assert_array_equal(got["position"], reference["position"])
    np.testing.assert_array_equal(got["velocity"], reference["velocity"])
    if core.frictional:
        np.testing.assert_array_equal(got["angular_velocity"], reference["angular_velocity"])
        assert np.abs(reference["angular_velocity"]).max() > 1.0  # the contacts did spin the particles
    # the energy sums over ranks in another order: equal to round-off
    np.testing.assert_allclose(got["kinetic_energy"], core.step_diagnostics()["kinetic_energy"], rtol=1e-12)
    # the run did move particles between blocks
    dec = (_core.choose_decomposition(case.cells, case.periodic, ranks) if blocks == "auto" else
           _core.Decomposition(case.cells, [int(b) for b in blocks.split("x")], case.periodic))
    start = _core.particle_owners(dec, [0.0, 0.0, 0.0], case.box_length, case.periodic, init["position"])
    end = _core.particle_owners(dec, [0.0, 0.0, 0.0], case.box_length, case.periodic, reference["position"])
    assert np.count_nonzero(start != end) > 10
