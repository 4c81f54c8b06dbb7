"""Fill in derived values (time step, stiffness, force range, inlet velocity, 2-D thickness)
and check the constraints that relate several keys."""

from __future__ import annotations

import math
from pathlib import Path

from ..physics.correlations import minimum_fluidization_velocity
from .errors import CaseError
from .size_distribution import SECTION as SIZE_SECTION, SizeDistribution, size_distribution

MAX_SIMPLE_CUBIC_FRACTION = math.pi / 6.0
RANDOM_MAX_SOLID_FRACTION = 0.3  # simulation/random_packing.py
DEFAULT_DIAMETER = 2.1e-4  # d_p of Table 1 [m]
PARTICLE_FILE_SUFFIXES = (".npz", ".csv", ".h5", ".hdf5")

# Smallest tau_col / dt accepted. The spring's angular frequency is omega = sqrt(k / m_ab) =
# 2 / tau_col (Eq. 21), so omega dt = 2 dt / tau_col. Velocity Verlet diverges for omega dt > 2
# (tau_col < dt); the midpoint RK2 gains sqrt(1 + (omega dt)^4 / 4) in amplitude per step over
# the pi / (omega dt) steps of a contact, about exp(pi (dt / tau_col)^3) per collision. At
# tau_col = 3 dt that is 12 % (measured: +9 % on e = 0.9, from +30 % at 2 dt and +70 % at
# 1.5 dt); Verlet is a factor 3 inside its limit there, its mean e within 1 % for e >= 0.9
# (measured over contact onsets, tests/particles/test_collisions.py's set-up).
MIN_COLLISION_TIME_RATIO = 3.0


def default_gas_cfl_limit(sub_iterations: int, dimension: int = 3) -> float:
    """The gas CFL the gas step is held below unless the case says (time.gas_cfl_limit), from
    the range its explicit convection, iterated `sub_iterations` times, stays stable in
    (tests/gas/test_convective_stability.py, docs/gas.md). Two make Heun's scheme: noise in a
    gas-only flow outgrows the paper's grid viscosity from a CFL of about 0.35, while in a bed
    the drag damps it and runs went on at up to 0.54 (validation/README.md): 0.5. Three are
    stable while the CFLs summed over the directions stay below 2: 0.8 of that bound shared by
    the active directions, 0.8 in 2-D and 0.53 in 3-D (the limit applies to the largest)."""
    return 0.5 if sub_iterations <= 2 else 1.6 / dimension


def lattice_spacing(diameter: float, solid_fraction: float) -> float:
    """Simple-cubic spacing s with (pi/6) d^3 / s^3 = solid fraction."""
    return diameter * (math.pi / (6.0 * solid_fraction)) ** (1.0 / 3.0)


def bed_lattice_spacing(sizes: SizeDistribution, solid_fraction: float) -> float:
    """Simple-cubic spacing s with <V_p> / s^3 = solid fraction (the mean particle volume)."""
    if sizes.smallest == sizes.largest:
        return lattice_spacing(sizes.smallest, solid_fraction)
    return (sizes.mean_volume / solid_fraction) ** (1.0 / 3.0)


def case_sizes(sections: dict) -> SizeDistribution:
    """The case's size distribution (a single size: particles.diameter)."""
    return size_distribution(sections[SIZE_SECTION], sections["particles"]["diameter"])


def _resolve_diameter(sections: dict) -> SizeDistribution:
    """particles.diameter: given, the default of Table 1, or a distribution's Sauter mean."""
    part, dist = sections["particles"], sections[SIZE_SECTION]
    if dist["kind"] == "single":
        if part["diameter"] is None:
            part["diameter"] = DEFAULT_DIAMETER
        return case_sizes(sections)
    sizes = case_sizes(sections)
    given = part["diameter"]  # a resolved case writes the Sauter mean back: that one is accepted
    _require(given is None or abs(given - sizes.sauter_mean) <= 1e-9 * sizes.sauter_mean, "particles.diameter", given,
             f"must not be given with {SIZE_SECTION}.kind = '{dist['kind']}': the distribution sets the "
             f"sizes, and its Sauter mean d_32 = {sizes.sauter_mean:.6g} m is the nominal diameter")
    part["diameter"] = sizes.sauter_mean
    if dist["kind"] != "discrete":
        dist["min"], dist["max"] = sizes.smallest, sizes.largest
    return sizes


def particle_mass(diameter: float, density: float) -> float:
    return math.pi / 6.0 * density * diameter**3


def collision_time(diameter: float, density: float, stiffness: float) -> float:
    """tau_col = 2 sqrt(m_ab / k) of Eq. 21 for two particles of this diameter, m_ab = m_p / 2."""
    return 2.0 * math.sqrt(0.5 * particle_mass(diameter, density) / stiffness)


def default_stiffness(diameter: float, density: float, time_step: float, ratio: float) -> float:
    """k such that tau_col = 2 sqrt(m_ab / k) (Eq. 21) equals ratio * time_step, m_ab = m_p / 2."""
    reduced_mass = 0.5 * particle_mass(diameter, density)
    return 4.0 * reduced_mass / (ratio * time_step) ** 2


def _require(ok: bool, key: str, value, allowed: str) -> None:
    if not ok:
        raise CaseError(key, value, allowed)


def _check_positive(sections: dict) -> None:
    positive = {
        "gas": ["density", "viscosity"],
        "particles": ["density"],
        "time": ["particle_cfl", "velocity_scale", "collision_time_ratio"],
    }
    for section, names in positive.items():
        for name in names:
            v = sections[section][name]
            _require(v > 0, f"{section}.{name}", v, "must be > 0")
    optional_positive = [("particles", "stiffness"), ("time", "time_step"), ("domain", "thickness")]
    for section, name in optional_positive:
        v = sections[section][name]
        _require(v is None or v > 0, f"{section}.{name}", v, "must be > 0")
    non_negative = [("time", "end_time"), ("physics", "gravity"), ("numerics", "neighbor_skin"),
                    ("numerics", "threads"), ("output", "snapshot_interval"),
                    ("output", "checkpoint_interval"), ("output", "progress_interval"),
                    ("gas", "inlet_velocity"), ("gas", "inlet_velocity_factor"),
                    ("particles", "force_range")]
    for section, name in non_negative:
        v = sections[section][name]
        _require(v is None or v >= 0, f"{section}.{name}", v, "must be >= 0")
    for name in ("sort_interval",):
        v = sections["numerics"][name]
        _require(v >= 1, f"numerics.{name}", v, "must be >= 1")
    v = sections["numerics"]["decomposition"]
    dimension = sections["domain"]["dimension"]
    _require(v is None or (len(v) == dimension and all(b >= 1 for b in v)), "numerics.decomposition", v,
             f"must give {dimension} block counts >= 1, one per direction (a {dimension}-D case)")
    v = sections["numerics"]["max_overlap_ratio"]
    _require(0.0 < v <= 0.5, "numerics.max_overlap_ratio", v,
             "must lie in (0, 0.5]: beyond 0.5 a particle's centre may have crossed a wall unnoticed")
    v = sections["analysis"]["every_steps"]
    _require(v >= 1, "analysis.every_steps", v, "must be >= 1")
    v = sections["analysis"]["catchment_area"]
    _require(v is None or v > 0, "analysis.catchment_area", v, "must be > 0")
    v = sections["output"]["diagnostics_interval"]
    _require(v >= 1, "output.diagnostics_interval", v, "must be >= 1")
    v = sections["time"]["collision_time_ratio"]
    _require(v >= MIN_COLLISION_TIME_RATIO, "time.collision_time_ratio", v,
             f"must be >= {MIN_COLLISION_TIME_RATIO:g}: fewer steps per collision time gain energy in collisions")


def _resolve_domain(sections: dict, spacing: float, contact_size: float, several_sizes: bool = False) -> None:
    dom = sections["domain"]
    dim = dom["dimension"]
    _require(dim in (2, 3), "domain.dimension", dim, "must be 2 or 3")
    _require(len(dom["length"]) == dim, "domain.length", dom["length"], f"must have {dim} values for dimension {dim}")
    _require(len(dom["cells"]) == dim, "domain.cells", dom["cells"], f"must have {dim} values for dimension {dim}")
    _require(len(dom["periodic"]) == 3, "domain.periodic", dom["periodic"], "must have 3 values (x, y, z)")
    for i, L in enumerate(dom["length"]):
        _require(L > 0, f"domain.length[{i}]", L, "must be > 0")
    for i, n in enumerate(dom["cells"]):
        _require(n >= 1, f"domain.cells[{i}]", n, "must be >= 1")
    _require(not dom["periodic"][0], "domain.periodic[0]", True,
             "x is the vertical inflow/outflow direction and cannot be periodic")
    if dim == 2:
        _require(dom["periodic"][2], "domain.periodic[2]", False, "must be true in 2-D (one periodic particle layer)")
        if dom["thickness"] is None:  # a size distribution's spacing may not hold its largest
            dom["thickness"] = spacing if not several_sizes else max(spacing, contact_size)
        _require(dom["thickness"] >= contact_size, "domain.thickness", dom["thickness"],
                 f"must be >= the largest d_p + force_range = {contact_size:.6g} m so a particle never touches its own periodic image")
    else:
        _require(dom["thickness"] is None, "domain.thickness", dom["thickness"], "only allowed in 2-D")


def _check_pressure_solver(sections: dict) -> None:
    """The FFT solver transforms the lateral directions: each must be periodic or one cell."""
    dom = sections["domain"]
    if sections["gas"]["pressure_solver"] != "fft":
        return
    for axis, cells in zip((1, 2), grid_cells(sections)[1:]):
        _require(dom["periodic"][axis] or cells == 1, "gas.pressure_solver", "fft",
                 f"needs periodic lateral sides, but domain.periodic[{axis}] is false: use 'multigrid' or 'auto'")


def _check_collision_resolution(sections: dict, step_derived: bool) -> None:
    """With a given stiffness, the step must resolve the contact of the two smallest particles,
    the shortest (see MIN_COLLISION_TIME_RATIO)."""
    part, dt = sections["particles"], sections["time"]["time_step"]
    tau = collision_time(case_sizes(sections).smallest, part["density"], part["stiffness"])
    limit = tau / MIN_COLLISION_TIME_RATIO
    why = " (derived from time.particle_cfl: set time.time_step)" if step_derived else ""
    _require(dt <= limit * (1.0 + 1e-9), "time.time_step", dt,
             f"must be <= tau_col / {MIN_COLLISION_TIME_RATIO:g} = {limit:.3g} s{why}: particles.stiffness = "
             f"{part['stiffness']:.6g} N/m gives tau_col = 2 sqrt(m_ab / k) = {tau:.3g} s (Eq. 21), and the "
             f"integrators gain energy in collisions resolved by fewer than {MIN_COLLISION_TIME_RATIO:g} steps")


def box_length(sections: dict) -> list[float]:
    dom = sections["domain"]
    return list(dom["length"]) + ([dom["thickness"]] if dom["dimension"] == 2 else [])


# Hertz-Mindlin: steps per contact at the fastest expected impact (time.velocity_scale) that a
# derived time step takes, and the fewest that a given one may take (the linear law's 7.9 and
# 4.7 at tau_col = 5 and 3 dt).
HERTZ_STEPS_PER_CONTACT = 8.0
HERTZ_MIN_STEPS_PER_CONTACT = 5.0


def hertz_contact_time(part: dict, speed: float, diameter: float | None = None) -> float:
    """Duration of an elastic Hertz impact of two particles of this size (default: the nominal)
    at relative speed `speed`: 2.87 (m*^2 / (R* E*^2 v))^(1/5), m* = m/2, R* = r/2,
    E* = E / (2 (1 - nu^2)). Faster impacts, and smaller particles, are shorter."""
    d = part["diameter"] if diameter is None else diameter
    effective_young = part["young_modulus"] / (2.0 * (1.0 - part["poisson_ratio"] ** 2))
    reduced_mass = 0.5 * particle_mass(d, part["density"])
    return 2.87 * (reduced_mass**2 / (0.25 * d * effective_young**2 * speed)) ** 0.2


def _check_contact_law(part: dict) -> None:
    _require(part["contact_law"] in ("linear", "hertz_mindlin"), "particles.contact_law", part["contact_law"],
             "must be 'linear' or 'hertz_mindlin'")
    if part["contact_law"] != "hertz_mindlin":
        return
    _require(part["young_modulus"] is not None and part["young_modulus"] > 0.0, "particles.young_modulus",
             part["young_modulus"], "must be given, > 0 [Pa], with contact_law = 'hertz_mindlin'")
    _require(-1.0 < part["poisson_ratio"] <= 0.5, "particles.poisson_ratio", part["poisson_ratio"], "must lie in (-1, 0.5]")


def _check_hertz_resolution(sections: dict) -> None:
    part, time = sections["particles"], sections["time"]
    contact = hertz_contact_time(part, time["velocity_scale"], case_sizes(sections).smallest)
    limit = contact / HERTZ_MIN_STEPS_PER_CONTACT
    _require(time["time_step"] <= limit * (1 + 1e-12), "time.time_step", time["time_step"],
             f"must be <= {limit:.3g} s: a Hertz contact of two particles at time.velocity_scale = "
             f"{time['velocity_scale']:g} m/s lasts {contact:.3g} s (E = {part['young_modulus']:.4g} Pa), which needs "
             f"{HERTZ_MIN_STEPS_PER_CONTACT:g} steps at least (lower time.time_step or particles.young_modulus)")


def _resolve_friction(part: dict) -> None:
    """The tangential contact law's coefficients (Cundall-Strack), from the normal law's where
    not given."""
    _require(part["friction"] >= 0.0, "particles.friction", part["friction"], "must be >= 0 (0: frictionless)")
    if part["wall_friction"] is None:
        part["wall_friction"] = part["friction"]
    _require(part["wall_friction"] >= 0.0, "particles.wall_friction", part["wall_friction"], "must be >= 0 (0: frictionless)")
    if part["tangential_stiffness"] is None:
        part["tangential_stiffness"] = 2.0 / 7.0 * part["stiffness"]
    _require(part["tangential_stiffness"] > 0.0, "particles.tangential_stiffness", part["tangential_stiffness"], "must be > 0")
    _require(part["rolling_friction"] >= 0.0, "particles.rolling_friction", part["rolling_friction"], "must be >= 0 (0: none)")
    if part["wall_rolling_friction"] is None:
        part["wall_rolling_friction"] = part["rolling_friction"]
    _require(part["wall_rolling_friction"] >= 0.0, "particles.wall_rolling_friction", part["wall_rolling_friction"],
             "must be >= 0 (0: none)")
    _require(part["rolling_damping"] >= 0.0, "particles.rolling_damping", part["rolling_damping"], "must be >= 0")
    rolls = part["rolling_friction"] > 0.0 or part["wall_rolling_friction"] > 0.0
    slides = part["friction"] > 0.0 or part["wall_friction"] > 0.0
    _require(slides or not rolls, "particles.rolling_friction",
             part["rolling_friction"] if part["rolling_friction"] > 0.0 else part["wall_rolling_friction"],
             "needs particles.friction > 0 (or wall_friction > 0): without sliding friction nothing makes the particles roll")
    if part["tangential_restitution"] is None:
        part["tangential_restitution"] = part["restitution"]
    _require(0.0 < part["tangential_restitution"] <= 1.0, "particles.tangential_restitution",
             part["tangential_restitution"], "must lie in (0, 1] (1: no tangential dashpot)")


def grid_cells(sections: dict) -> list[int]:
    dom = sections["domain"]
    return list(dom["cells"]) + ([1] if dom["dimension"] == 2 else [])


def resolve(sections: dict, base_dir: Path | None = None) -> dict:
    """Return the sections with every derived value filled in; raise CaseError on conflicts."""
    _check_positive(sections)
    part, init, time, gas = sections["particles"], sections["particles.initial"], sections["time"], sections["gas"]
    _require(part["diameter"] is None or part["diameter"] > 0, "particles.diameter", part["diameter"], "must be > 0")
    sizes = _resolve_diameter(sections)
    d = part["diameter"]  # nominal: the Sauter mean of a distribution
    d_small, d_large = sizes.smallest, sizes.largest
    _require(0.0 < part["restitution"] < 1.0, "particles.restitution", part["restitution"], "must lie in (0, 1)")
    if part["force_range"] is None:
        part["force_range"] = 0.05 * d_small
    phi = init["solid_fraction"]
    _require(0.0 < phi <= MAX_SIMPLE_CUBIC_FRACTION, "particles.initial.solid_fraction", phi,
             f"must lie in (0, pi/6 = {MAX_SIMPLE_CUBIC_FRACTION:.4f}]" +
             (" for a simple-cubic lattice" if init["kind"] == "lattice" else ""))
    spacing = bed_lattice_spacing(sizes, phi)
    if d_large > d_small and init["kind"] == "lattice":
        densest = sizes.mean_volume / d_large**3
        _require(phi <= densest * (1 + 1e-12), "particles.initial.solid_fraction", phi,
                 f"must be <= {densest:.4g} for this size distribution: the lattice spacing must hold the "
                 f"largest particle ({d_large:.6g} m)")
    contact_size = d_large + part["force_range"]
    _resolve_domain(sections, spacing, contact_size, d_large > d_small)

    lengths, cells = box_length(sections), grid_cells(sections)
    for i in range(3):
        dx = lengths[i] / cells[i]
        _require(dx >= contact_size, "domain.cells", sections["domain"]["cells"],
                 f"cell size along axis {i} is {dx:.6g} m, smaller than the largest d_p + force_range = {contact_size:.6g} m")
    _require(0.0 <= init["jitter"] <= 1.0, "particles.initial.jitter", init["jitter"], "must lie in [0, 1]")
    _require(init["kind"] in ("lattice", "random", "file"), "particles.initial.kind", init["kind"],
             "must be 'lattice', 'random' or 'file'")
    _require(init["kind"] != "random" or phi <= RANDOM_MAX_SOLID_FRACTION, "particles.initial.solid_fraction", phi,
             f"must be <= {RANDOM_MAX_SOLID_FRACTION:g} with kind = 'random' (random sequential placement jams near 0.3 in a walled box; lower it if the placement stalls)")
    if init["kind"] == "random":
        H0 = init["height"]
        _require(d_large + 2 * part["force_range"] < H0 <= lengths[0], "particles.initial.height", H0,
                 f"must lie in ({d_large + 2 * part['force_range']:.6g}, Lx = {lengths[0]}] m: above the largest "
                 "particle and its force range, inside the box")
        count = round(phi * H0 * lengths[1] * lengths[2] / sizes.mean_volume)
        _require(count >= 1, "particles.initial.solid_fraction", phi,
                 f"leaves no particle in the bed region ({count} at this height): raise it or particles.initial.height")
    elif init["kind"] == "lattice":
        H0 = init["height"]
        _require(0 < H0 <= lengths[0], "particles.initial.height", H0, f"must lie in (0, Lx = {lengths[0]}] m")
        for i in (1, 2):
            _require(lengths[i] + 1e-12 >= spacing, f"domain.length[{i}]" if i < len(sections['domain']['length']) else "domain.thickness",
                     lengths[i], f"must hold at least one lattice spacing ({spacing:.6g} m)")
    else:
        path = Path(init["file"])
        if base_dir is not None and not path.is_absolute():
            path = base_dir / path
        _require(init["file"] != "" and path.is_file() and path.suffix.lower() in PARTICLE_FILE_SUFFIXES,
                 "particles.initial.file", init["file"], f"must name an existing {', '.join(PARTICLE_FILE_SUFFIXES)} file")
        init["file"] = str(path.resolve())

    if time["gas_cfl_limit"] is None:
        time["gas_cfl_limit"] = default_gas_cfl_limit(gas["sub_iterations"], sections["domain"]["dimension"])
    _require(time["integrator"] in ("rk2", "verlet"), "time.integrator", time["integrator"], "must be 'rk2' or 'verlet'")
    _require(time["particle_substeps"] >= 1, "time.particle_substeps", time["particle_substeps"], "must be >= 1")
    _require(0.0 <= time["gas_cfl_limit"] < 1.0, "time.gas_cfl_limit", time["gas_cfl_limit"],
             "must be in [0, 1): the gas step is stable below a CFL of about 1 (0 keeps it fixed)")
    _require(gas["drag_law"] in ("beetstra", "wen_yu", "gidaspow"), "gas.drag_law", gas["drag_law"],
             "must be 'beetstra', 'wen_yu' or 'gidaspow'")
    _require(gas["drag_reynolds"] in ("interstitial", "superficial"), "gas.drag_reynolds", gas["drag_reynolds"],
             "must be 'interstitial' or 'superficial'")
    _require(gas["drag_update"] in ("gas_step", "particle_step"), "gas.drag_update", gas["drag_update"],
             "must be 'gas_step' or 'particle_step'")
    _require(gas["coupling"] in ("two_way", "one_way"), "gas.coupling", gas["coupling"], "must be 'two_way' or 'one_way'")
    _require(gas["wall"] in ("slip", "no_slip"), "gas.wall", gas["wall"], "must be 'slip' or 'no_slip'")
    _require(gas["mollifier"] in ("tensor", "radial"), "gas.mollifier", gas["mollifier"], "must be 'tensor' or 'radial'")
    _require(0.0 <= gas["inlet_ramp_time"] < math.inf, "gas.inlet_ramp_time", gas["inlet_ramp_time"],
             "must be a finite time >= 0 s (0: the full inlet velocity from the start)")
    _require(gas["sub_iterations"] >= 1, "gas.sub_iterations", gas["sub_iterations"], "must be >= 1")
    _require(gas["pressure_solver"] in ("auto", "fft", "multigrid", "hypre"), "gas.pressure_solver",
             gas["pressure_solver"], "must be 'auto', 'fft', 'multigrid' or 'hypre' (several ranks only)")
    _require(0.0 < gas["volume_fraction_floor"] < 1.0, "gas.volume_fraction_floor", gas["volume_fraction_floor"],
             "must lie in (0, 1)")
    _check_pressure_solver(sections)
    _check_contact_law(part)
    step_derived = time["time_step"] is None
    if step_derived:
        time["time_step"] = time["particle_cfl"] * d_small / time["velocity_scale"]
        if part["contact_law"] == "hertz_mindlin":  # the contact at the fastest expected impact, resolved
            contact = hertz_contact_time(part, time["velocity_scale"], d_small)
            time["time_step"] = min(time["time_step"], contact / HERTZ_STEPS_PER_CONTACT)
    if part["contact_law"] == "hertz_mindlin":
        _check_hertz_resolution(sections)
    if part["stiffness"] is None:
        part["stiffness"] = default_stiffness(d_small, part["density"], time["time_step"], time["collision_time_ratio"])
    else:
        _check_collision_resolution(sections, step_derived)
    _resolve_friction(part)
    if gas["inlet_velocity"] is None:
        umf = minimum_fluidization_velocity(d, part["density"], gas["density"], gas["viscosity"], sections["physics"]["gravity"])
        gas["inlet_velocity"] = gas["inlet_velocity_factor"] * umf
    out = sections["output"]
    if out["directory"] == "":
        out["directory"] = str(Path("runs") / sections[""]["name"])
    return sections
