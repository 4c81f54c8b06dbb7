"""What to tell the user when the core's health check stops a run (cpp/core/health.hpp): the
quantity, the particle or cell, the step, and the likely cause. This runs only after a failure,
so it may take the passes over the state that the per-step check avoids."""

from __future__ import annotations

import numpy as np

from ..case.resolve import default_gas_cfl_limit
from .pair_search import pairs_within


def failure_message(sim, issue: str, step: int, value: float) -> str:
    where = {"particle_not_finite": _non_finite_particle, "overlap": _largest_overlap,
             "gas_not_finite": _non_finite_cell}[issue](sim, value)
    return f"run stopped at step {step} (t = {step * sim.time_step:.6g} s): {where}; {likely_cause(sim, issue)}"


def _particle(sim, i: int) -> str:
    return f"particle {int(sim.particles.id[i])}"


def _non_finite_particle(sim, _value) -> str:
    P = sim.particles
    for name, array in (("position", P.position), ("velocity", P.velocity), ("force", P.force)):
        bad = np.flatnonzero(~np.all(np.isfinite(array), axis=1))
        if len(bad):
            return f"{_particle(sim, bad[0])} has a non-finite {name} ({len(bad)} particles in all)"
    return "a particle velocity became non-finite"


def _largest_overlap(sim, value: float) -> str:
    limit = sim.case.numerics.max_overlap_ratio
    head = f"an overlap of {value:.3g} exceeds numerics.max_overlap_ratio = {limit:g}"
    wall = _deepest_wall_contact(sim)
    pair = _deepest_pair(sim)
    if wall is not None and (pair is None or wall[0] >= pair[0]):
        return f"{head}; deepest now: {_particle(sim, wall[1])}, {wall[0]:.3g} d_p into the wall at {wall[2]}"
    if pair is not None:
        return (f"{head}; deepest now: {_particle(sim, pair[1])} and {_particle(sim, pair[2])}, their centres "
                f"{1.0 - pair[0]:.3g} of a contact diameter apart")
    return head


def _deepest_wall_contact(sim):
    """(penetration over d_p, index, wall) of the particle deepest into a wall, or None."""
    x = np.asarray(sim.particles.position)
    r = 0.5 * np.asarray(sim.particles.diameter)
    best = None
    for axis, periodic in enumerate(sim.grid.periodic):
        if periodic:
            continue
        lo, hi = sim.grid.lo[axis], sim.grid.lo[axis] + sim.grid.length[axis]
        for side, depth in ((f"{'xyz'[axis]} = {lo:g} m", r - (x[:, axis] - lo)), (f"{'xyz'[axis]} = {hi:g} m", r - (hi - x[:, axis]))):
            i = int(np.argmax(depth))
            ratio = depth[i] / (2.0 * r[i])
            if best is None or ratio > best[0]:
                best = (ratio, i, side)
    return best if best is not None and best[0] > 0 else None


def _deepest_pair(sim):
    """(overlap over contact diameter, i, j) of the most compressed pair, or None."""
    d = np.asarray(sim.particles.diameter)
    pairs, distance = pairs_within(sim.particles.position, d.max(), sim.grid.lo, sim.grid.length, sim.grid.periodic)
    if len(pairs) == 0:
        return None
    ratio = 1.0 - distance / (0.5 * (d[pairs[:, 0]] + d[pairs[:, 1]]))
    k = int(np.argmax(ratio))
    return (ratio[k], int(pairs[k, 0]), int(pairs[k, 1])) if ratio[k] > 0 else None


def _non_finite_cell(sim, _value) -> str:
    gas = sim.coupling.gas
    fields = [("volume fraction", gas.volume_fraction)]
    fields += [(f"velocity ({'xyz'[c]})", gas.superficial_velocity[c]) for c in range(3)]
    fields += [("pressure", gas.pressure)]
    for name, array in fields:
        bad = np.argwhere(~np.isfinite(np.asarray(array)))
        if len(bad) == np.asarray(array).size:
            return f"the gas {name} is not finite in any cell (the pressure solve spreads a bad value over the box)"
        if len(bad):
            cell = tuple(int(v) for v in bad[0][:3])
            return f"the gas {name} is not finite in cell {cell} ({len(bad)} values in all)"
    return "a sum over the gas cells became non-finite"


#: A gas CFL (max |u_g| dt_gas / dx) in the gas steps before a failure above GAS_CFL_BLAME
#: times the larger of the run's limit and the range its sub-iterations hold stable
#: (case.resolve.default_gas_cfl_limit) names the gas step as the cause. The control itself
#: lets the CFL pass its limit by up to about 20 % before it cuts the gas step.
GAS_CFL_BLAME = 1.5
#: The gas steps before the failure that are looked at.
RECENT_GAS_STEPS = 50


def likely_cause(sim, issue: str = "") -> str:
    """The usual suspects, with their numbers: the gas CFL measured in the gas steps before the
    failure (first when it exceeded the stable range of the gas step by far: the particles'
    speeds then follow from the gas), the time step against the collision time (Eq. 21), the
    particles' CFL (Eq. 20), the gas CFL of the inlet flow."""
    case = sim.case
    causes = []
    stable = default_gas_cfl_limit(case.gas.sub_iterations, case.domain.dimension)
    recent = _recent_gas_cfl(sim)
    if recent > GAS_CFL_BLAME * max(stable, case.time.gas_cfl_limit):
        more = " or raise gas.sub_iterations to 3" if case.gas.sub_iterations <= 2 else ""
        causes.append(f"the gas crossed up to {recent:.3g} cells per gas step in the gas steps before (gas CFL, "
                      f"coupling.csv; {case.gas.sub_iterations} sub-iterations hold it stable below {stable:.2g}), and "
                      f"the particles' speeds follow from the gas: lower time.particle_substeps (now "
                      f"{case.time.particle_substeps}) or time.time_step{more}")
    ratio = case.collision_time / sim.time_step
    if ratio < case.time.collision_time_ratio:
        causes.append(f"the time step is tau_col / {ratio:.3g}, the paper asks for tau_col / 5 (Eq. 21): "
                      "lower time.time_step or particles.stiffness")
    cfl = sim.diagnostics["max_cfl"]
    good = cfl[np.isfinite(cfl)]
    if len(good) and good.max() > case.time.particle_cfl:
        causes.append(f"particles moved up to {good.max():.3g} d_p per step (CFL_p limit {case.time.particle_cfl:g}, "
                      "Eq. 20): lower time.time_step")
    if issue == "overlap":  # v sqrt(m_ab / k) whatever dt: a shorter step alone does not help
        causes.append(f"springs too soft for the impacts: raise particles.stiffness (now {case.particles.stiffness:.4g} "
                      "N/m; up to tau_col = 3 dt, Eq. 21, on a restart, which keeps time.time_step)")
    if sim.coupling is not None:
        gas_cfl = case.gas.inlet_velocity * sim.coupling.gas_time_step / min(sim.grid.spacing)
        if gas_cfl > 0.5:
            causes.append(f"the inlet flow crosses {gas_cfl:.3g} cells per gas step (gas CFL): lower time.time_step "
                          "or time.particle_substeps")
    if not causes:
        causes.append("forces too large for the time step (gravity, inlet velocity, stiffness): lower time.time_step")
    return "likely cause: " + "; ".join(causes)


def _recent_gas_cfl(sim) -> float:
    """The largest finite gas CFL of the last RECENT_GAS_STEPS gas steps (0 without gas)."""
    if sim.coupling is None:
        return 0.0
    values = np.asarray(getattr(sim, "_coupling_rows", {}).get("gas_cfl", [])[-RECENT_GAS_STEPS:], dtype=float)
    values = values[np.isfinite(values)]
    return float(values.max()) if len(values) else 0.0
