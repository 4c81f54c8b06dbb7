"""Built-in cases: the paper's Tables 1-3, encoded as printed, plus small demos.

Table 1 (gas and particle properties) gives the schema's defaults. Table 2 is not
self-consistent everywhere (see docs/cases.md): the particle counts of P3-P5, R1-R5 and 3D follow
from a simple-cubic lattice of spacing d_p (pi / (6 * 0.4))^(1/3) = 2.297e-4 m filling
H0 = 0.075 m (326 sites high), which is what these cases generate; P1 and P2 print 53,138 and
79,544 particles, which match neither their widths (0.05 m, 0.0625 m) nor their grids, so the
lattice gives 70,742 and 88,672 there. R3's text mentions a 4 H0 reactor while the table gives
0.15 m; the table is used. Override any key with --set.
"""

from __future__ import annotations

# name: (Lx, Ly, nx, ny, U_in / U_mf, n_p as printed)
TABLE_2 = {
    "P1": (0.15, 0.05, 384, 48, 5.0, 53_138),
    "P2": (0.15, 0.0625, 384, 96, 5.0, 79_544),
    "P3": (0.15, 0.075, 384, 192, 5.0, 106_276),
    "P4": (0.15, 0.15, 384, 384, 5.0, 212_552),
    "P5": (0.15, 0.3, 384, 768, 5.0, 425_430),
    "R1": (0.15, 0.15, 384, 384, 3.75, 212_552),
    "R2": (0.15, 0.15, 384, 384, 4.0, 212_552),
    "R3": (0.15, 0.15, 384, 384, 5.0, 212_552),
    "R4": (0.3, 0.15, 768, 384, 7.0, 212_552),
    "R5": (0.3, 0.15, 768, 384, 9.0, 212_552),
}

# Table 3: (Lx, Ly, Lz, nx, ny, nz, U_in / U_mf, n_p)
TABLE_3 = {"3D": (0.15, 0.075, 0.075, 384, 192, 192, 5.0, 34_645_976)}

PRINTED_PARTICLE_COUNT = {**{k: v[-1] for k, v in TABLE_2.items()}, **{k: v[-1] for k, v in TABLE_3.items()}}


def _paper_case(name: str) -> dict:
    if name in TABLE_2:
        Lx, Ly, nx, ny, factor, n_p = TABLE_2[name]
        domain = {"dimension": 2, "length": [Lx, Ly], "cells": [nx, ny], "periodic": [False, True, True]}
        what = f"2-D bed of Table 2, {Lx} x {Ly} m, {nx} x {ny} cells, U_in = {factor} U_mf (printed n_p = {n_p:,})"
    else:
        Lx, Ly, Lz, nx, ny, nz, factor, n_p = TABLE_3[name]
        domain = {"dimension": 3, "length": [Lx, Ly, Lz], "cells": [nx, ny, nz], "periodic": [False, True, True]}
        what = f"3-D bed of Table 3, {Lx} x {Ly} x {Lz} m, U_in = {factor} U_mf (n_p = {n_p:,})"
    return {
        "name": name,
        "description": what,
        "domain": domain,
        "gas": {"inlet_velocity_factor": factor},
        "particles": {"restitution": 0.9, "initial": {"kind": "lattice", "solid_fraction": 0.4, "height": 0.075}},
        "time": {"end_time": 1.0},
        "output": {"snapshot_interval": 0.01, "checkpoint_interval": 0.1},
    }


def _demo(name: str, dimension: int) -> dict:
    """A small fluidized bed that runs in under a minute on a laptop; its lattice is jittered so
    that the flow does not stay laterally uniform (an exact lattice lifts as a plug)."""
    if dimension == 2:
        domain = {"dimension": 2, "length": [0.03, 0.0096], "cells": [76, 24], "periodic": [False, True, True]}
        what = "small 2-D fluidized bed (about 1,000 particles) at 5 U_mf"
    else:
        domain = {"dimension": 3, "length": [0.016, 0.004, 0.004], "cells": [40, 10, 10], "periodic": [False, True, True]}
        what = "small 3-D fluidized bed (about 5,000 particles) at 5 U_mf"
    return {
        "name": name,
        "description": what,
        "domain": domain,
        "particles": {"initial": {"kind": "lattice", "solid_fraction": 0.4, "height": 0.006 if dimension == 2 else 0.004,
                                  "jitter": 0.5}},
        "time": {"end_time": 0.15},
        "output": {"snapshot_interval": 0.005, "checkpoint_interval": 0.05},
    }


def _slab() -> dict:
    """A laboratory pseudo-2-D bed: a thin 3-D slab, 10 d_p deep, closed by front, back and side
    walls (no-slip for the gas, frictional for the particles), which is how such beds are built and
    why their results differ from periodic ones."""
    return {
        "name": "slab-3d",
        "description": "walled pseudo-2-D slab, 10 d_p deep (about 8,000 frictional particles) at 5 U_mf",
        "domain": {"dimension": 3, "length": [0.03, 0.008, 0.0021], "cells": [60, 16, 4],
                   "periodic": [False, False, False]},
        "gas": {"wall": "no_slip"},
        "particles": {"friction": 0.3, "wall_friction": 0.3,
                      "initial": {"kind": "lattice", "solid_fraction": 0.4, "height": 0.006, "jitter": 0.5}},
        "time": {"end_time": 0.15},
        "output": {"snapshot_interval": 0.005, "checkpoint_interval": 0.05},
    }


def _bidisperse() -> dict:
    """A small 3-D bed of two sizes, 1.4e-4 and 2.8e-4 m, equal masses of each (the Sauter mean,
    1.87e-4 m, near the paper's d_p), packed at random and fluidized at 5 U_mf of the mixture:
    the drag takes its polydisperse form, the time step is the small particles'."""
    return {
        "name": "bidisperse-3d",
        "description": "small 3-D bed of two sizes, 2:1, equal masses (about 9,400 particles) at 5 U_mf",
        "domain": {"dimension": 3, "length": [0.016, 0.004, 0.004], "cells": [40, 10, 10], "periodic": [False, True, True]},
        "particles": {"size_distribution": {"kind": "discrete", "diameters": [1.4e-4, 2.8e-4], "fractions": [0.5, 0.5],
                                            "basis": "mass"},
                      "initial": {"kind": "random", "solid_fraction": 0.25, "height": 0.006}},
        "time": {"end_time": 0.15},
        "output": {"snapshot_interval": 0.005, "checkpoint_interval": 0.05},
    }


BUILTIN = {name: _paper_case(name) for name in [*TABLE_2, *TABLE_3]}
BUILTIN["demo-2d"] = _demo("demo-2d", 2)
BUILTIN["demo-3d"] = _demo("demo-3d", 3)
BUILTIN["slab-3d"] = _slab()
BUILTIN["bidisperse-3d"] = _bidisperse()
