"""The case schema: every section, key, type and default, in one table.

A case is a TOML document with the sections below. A key that is absent takes its default;
``None`` means "derived" (see :mod:`fluidbed.case.resolve`). Units are SI; index 0 of every
vector is the vertical x axis (the paper's streamwise direction).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Key:
    kind: str  # "float", "int", "bool", "str", "floats", "ints", "bools" (2 or 3), "list" (of floats)
    default: Any
    doc: str


SCHEMA: dict[str, dict[str, Key]] = {
    "": {
        "name": Key("str", "case", "short name of the case"),
        "description": Key("str", "", "one line about the case"),
    },
    "domain": {
        "dimension": Key("int", 2, "2: one particle layer, periodic and one lattice spacing thick in z; 3: full 3-D"),
        "length": Key("floats", [0.15, 0.15], "box edges [m]: [Lx, Ly] in 2-D, [Lx, Ly, Lz] in 3-D (x vertical)"),
        "cells": Key("ints", [384, 384], "gas cells per direction: [nx, ny] in 2-D, [nx, ny, nz] in 3-D"),
        "periodic": Key("bools", [False, True, True], "periodicity per direction; x (inflow/outflow) cannot be periodic"),
        "thickness": Key("float", None, "2-D only: z thickness [m]; default one lattice spacing of the initial bed"),
    },
    "gas": {
        "density": Key("float", 1.13, "gas density rho_f [kg/m^3] (Table 1)"),
        "viscosity": Key("float", 1.77e-5, "dynamic viscosity mu [Pa s] (Table 1)"),
        "inlet_velocity": Key("float", None, "superficial inlet velocity U_in [m/s]; default inlet_velocity_factor * U_mf"),
        "inlet_velocity_factor": Key("float", 5.0, "U_in / U_mf with U_mf from Eq. 22 (used when inlet_velocity is absent)"),
        "inlet_ramp_time": Key("float", 0.0, "time [s] over which the inlet velocity rises linearly from 0 to U_in at the start of a run (0: U_in from t = 0, as the paper starts)"),
        "enabled": Key("bool", True, "solve the gas phase and couple it to the particles (false: particles only)"),
        "coupling": Key("str", "two_way", "'two_way' (the paper's) or 'one_way' (the gas ignores the particles: eps_f = 1, no exchange force)"),
        "drag_law": Key("str", "beetstra", "'beetstra' (Eq. 12, the paper's), 'wen_yu' or 'gidaspow'"),
        "drag_update": Key("str", "gas_step", "'gas_step': beta of f_drag = beta (u_f - u_p) evaluated once per gas step (fast); 'particle_step': at every particle stage"),
        "drag_reynolds": Key("str", "interstitial", "slip in Re_p (Eq. 13): 'interstitial' |u_f - u_p| (the paper's) or 'superficial' eps_f |u_f - u_p|"),
        "sub_iterations": Key("int", 2, "Crank-Nicolson sub-iterations per gas step (>= 2: second order)"),
        "pressure_solver": Key("str", "auto", "'auto' (one process: FFT when y and z are periodic, else multigrid; several ranks: FFT across ranks for lateral cuts of a lateral-periodic box, else hypre), 'fft', 'multigrid' or 'hypre' (several ranks only)"),
        "wall": Key("str", "slip", "gas condition at walled lateral sides (domain.periodic false in y or z): 'slip' (no normal flow, free tangential) or 'no_slip' (the gas sticks to the wall)"),
        "volume_fraction_floor": Key("float", 0.2, "lower bound of eps_f handed to the gas (counted in the log when hit)"),
        "mollifier": Key("str", "tensor", "kernel spreading particle quantities onto the cells (§3.2): 'tensor' (Eq. 17's spline along each direction, at the radial kernel's second moment: exact weights, 2-3x faster) or 'radial' (Eq. 17 of the distance, as the paper writes it)"),
    },
    "particles": {
        "diameter": Key("float", None, "particle diameter d_p [m]; default 2.1e-4 (Table 1); with a size distribution, derived: its Sauter mean d_32 (giving both is refused)"),
        "density": Key("float", 3300.0, "particle density rho_p [kg/m^3] (Table 1)"),
        "restitution": Key("float", 0.9, "normal restitution coefficient e, 0 < e < 1 (not given in the paper)"),
        "force_range": Key("float", None, "force range lambda of Eq. 14 [m]; default 0.05 d_p (not given in the paper)"),
        "stiffness": Key("float", None, "spring stiffness k [N/m]; default from time_step <= tau_col / collision_time_ratio (Eq. 21)"),
        "contact_law": Key("str", "linear", "'linear' (the paper's spring-dashpot of stiffness k, Eqs. 14-15) or 'hertz_mindlin' (Hertz normal, Mindlin tangential stiffness, of young_modulus and poisson_ratio; stiffness and tangential_stiffness then unused)"),
        "young_modulus": Key("float", None, "Young's modulus E of the particles (and walls) [Pa]; needed by contact_law = 'hertz_mindlin'"),
        "poisson_ratio": Key("float", 0.3, "Poisson's ratio nu of the particles (and walls), for contact_law = 'hertz_mindlin'"),
        "friction": Key("float", 0.0, "Coulomb sliding friction mu of particle-particle contacts (0: the paper's frictionless, non-rotating spheres; above 0 the particles rotate)"),
        "wall_friction": Key("float", None, "sliding friction mu of particle-wall contacts; default particles.friction"),
        "tangential_stiffness": Key("float", None, "tangential spring stiffness k_t of Cundall-Strack contacts [N/m]; default 2/7 k (the tangential and normal oscillations then share one period)"),
        "rolling_friction": Key("float", 0.0, "rolling resistance mu_r of particle-particle contacts (elastic-plastic spring-dashpot, Ai et al. 2011; the torque is limited to mu_r R* |F_n|, R* = r_a r_b / (r_a + r_b)); needs friction > 0"),
        "wall_rolling_friction": Key("float", None, "rolling resistance mu_r of particle-wall contacts (R* = r); default particles.rolling_friction"),
        "rolling_damping": Key("float", 0.3, "damping ratio eta_r of the rolling dashpot, C_r = eta_r 2 sqrt(I_r k_r) (Ai et al. 2011)"),
        "tangential_restitution": Key("float", None, "restitution of the tangential oscillation, 0 < e_t <= 1, setting the tangential dashpot as e sets the normal one (1: none); default particles.restitution"),
    },
    "particles.size_distribution": {
        "kind": Key("str", "single", "'single' (every particle of particles.diameter), 'discrete' (diameters with fractions), 'normal' (mean, std) or 'lognormal' (median, geometric_std), the continuous laws between min and max"),
        "basis": Key("str", "number", "what the fractions or the law count: 'number' of particles or 'mass'"),
        "diameters": Key("list", [], "kind = 'discrete': the diameters [m]"),
        "fractions": Key("list", [], "kind = 'discrete': the number or mass fraction of each diameter, summing to 1"),
        "mean": Key("float", None, "kind = 'normal': mean diameter [m]"),
        "std": Key("float", None, "kind = 'normal': standard deviation [m]"),
        "median": Key("float", None, "kind = 'lognormal': median diameter [m] (of the number or mass, per basis)"),
        "geometric_std": Key("float", None, "kind = 'lognormal': geometric standard deviation sigma_g > 1"),
        "min": Key("float", None, "smallest diameter [m] of a continuous law; default mean - 3 std, or median / sigma_g^3"),
        "max": Key("float", None, "largest diameter [m] of a continuous law; default mean + 3 std, or median sigma_g^3"),
        "seed": Key("int", 0, "seed of the diameters' random order (and of the draws within each slice)"),
    },
    "particles.initial": {
        "kind": Key("str", "lattice", "'lattice' (simple cubic from the bottom), 'random' (non-overlapping random placement in [0, height], largest first: denser than a lattice for a size distribution) or 'file' (explicit particles)"),
        "solid_fraction": Key("float", 0.4, "solid fraction of the simple-cubic lattice (at most pi/6; with a size distribution, at most <V_p> / d_max^3) or of the random packing (at most 0.3)"),
        "height": Key("float", 0.075, "initial bed height H0 [m]: lattice rows or the random packing fill [0, height]"),
        "jitter": Key("float", 0.0, "random displacement of lattice sites, as a fraction of half the gap s - d_p - force_range (0: the exact lattice)"),
        "seed": Key("int", 0, "seed of the jitter's random numbers"),
        "file": Key("str", "", "kind = 'file': .npz, .csv or fluidbed snapshot .h5 with position [, velocity, diameter]"),
    },
    "time": {
        "end_time": Key("float", 0.01, "simulated time at which the run stops [s]"),
        "time_step": Key("float", None, "particle time step [s]; default particle_cfl * d_p / velocity_scale (Eq. 20)"),
        "particle_cfl": Key("float", 0.1, "limit of CFL_p = dt |u_p| / d_p (Eq. 20); the run warns when exceeded"),
        "velocity_scale": Key("float", 1.0, "largest particle speed expected [m/s], sets the default time step"),
        "collision_time_ratio": Key("float", 5.0, "tau_col / dt used to derive the stiffness (Eq. 21: dt <= tau_col / 5)"),
        "particle_substeps": Key("int", 5, "particle steps per gas step (the gas step is particle_substeps * time_step)"),
        "gas_cfl_limit": Key("float", None, "largest gas CFL |u_g| dt_gas / dx: above it the run takes fewer particle "
                             "steps per gas step, and gives them back once the gas is slower; 0 keeps the gas step fixed; "
                             "default the range gas.sub_iterations hold stable: 0.5 with 2; 0.8 in 2-D and 0.53 in 3-D with 3 or more"),
        "integrator": Key("str", "rk2", "'rk2' (the paper's 2nd-order Runge-Kutta, midpoint) or 'verlet' (velocity Verlet)"),
    },
    "physics": {
        "gravity": Key("float", 9.81, "gravitational acceleration g [m/s^2], acting along -x"),
    },
    "numerics": {
        "neighbor_skin": Key("float", 0.3, "neighbour-list skin as a fraction of d_p"),
        "sort_interval": Key("int", 1, "re-sort particles by bin at the first list build this many steps after the last sort; 1 sorts at every build, which also halves the neighbour search"),
        "threads": Key("int", 0, "OpenMP threads (per rank under mpirun); 0 uses all cores"),
        "decomposition": Key("ints", None, "blocks per direction [px, py(, pz)] across the ranks of `mpirun -np N` (their product is N); default: lateral cuts with the fewest seam faces (the vertical too if needed)"),
        "max_overlap_ratio": Key("float", 0.5, "the run stops when a contact's compression exceeds this fraction of the contact diameter (a wall's: of d_p, so 0.5 means a centre reached the wall); at most 0.5"),
    },
    "analysis": {
        "enabled": Key("bool", True, "run the on-the-fly analyses of §5 (bed height, profiles, tracers, bubbles) into RUN_DIR/analysis"),
        "every_steps": Key("int", 50, "steps between analysis calls"),
        "start_time": Key("float", 0.0, "time from which statistics are accumulated [s]"),
        "catchment_area": Key("float", None, "Darton's catchment area A0 [m^2] (Eq. 34); default one cell's area"),
    },
    "output": {
        "directory": Key("str", "", "run directory; default runs/<name>"),
        "snapshot_interval": Key("float", 0.0, "simulated time between snapshots [s]; 0: first and last only"),
        "checkpoint_interval": Key("float", 0.0, "simulated time between checkpoints [s]; 0: at the end only"),
        "diagnostics_interval": Key("int", 1, "steps between rows of diagnostics.csv"),
        "progress_interval": Key("float", 10.0, "wall seconds between progress log lines when not on a terminal"),
    },
}
