"""Initial particles: the paper's simple-cubic lattice, or explicit arrays / files."""

from __future__ import annotations

import csv
from pathlib import Path

import h5py
import numpy as np

from ..case import Case, CaseError


def lattice_particles(case: Case) -> dict:
    """Simple-cubic sites at spacing s, centres at (i + 1/2) s from the bottom and the sides."""
    s = case.lattice_spacing
    nx, ny, nz = case.lattice_sites
    i, j, k = np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij")
    position = (np.stack([i.ravel(), j.ravel(), k.ravel()], axis=1) + 0.5) * s
    jitter = case.particles.initial.jitter
    if jitter > 0:
        # displacements below half the gap keep every pair and the walls out of contact
        gap = s - case.particles.diameter - case.particles.force_range
        rng = np.random.default_rng(case.particles.initial.seed)
        position += rng.uniform(-1.0, 1.0, position.shape) * 0.5 * jitter * gap
    if case.dimension == 2:
        position[:, 2] = 0.5 * case.box_length[2]  # centred in the layer
    n = len(position)
    return {"position": position, "velocity": np.zeros((n, 3)), "diameter": np.full(n, case.particles.diameter)}


def read_particle_file(path: str | Path) -> dict:
    """position (n, 3) [, velocity (n, 3)] [, diameter (n,)] from .npz, .csv or a snapshot .h5."""
    path = Path(path)
    if path.suffix == ".npz":
        with np.load(path) as f:
            return {k: np.asarray(f[k], dtype=float) for k in ("position", "velocity", "diameter") if k in f}
    if path.suffix in (".h5", ".hdf5"):
        with h5py.File(path, "r") as f:
            g = f["particles"]
            return {k: g[k][...].astype(float) for k in ("position", "velocity", "diameter") if k in g}
    if path.suffix == ".csv":
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
        cols = {k: np.array([float(r[k]) for r in rows]) for k in rows[0]} if rows else {}
        out = {"position": np.stack([cols[c] for c in ("x", "y", "z")], axis=1)}
        if "u" in cols:
            out["velocity"] = np.stack([cols[c] for c in ("u", "v", "w")], axis=1)
        if "diameter" in cols:
            out["diameter"] = cols["diameter"]
        return out
    raise CaseError("particles.initial.file", str(path), "must end in .npz, .csv or .h5")


def checked_particles(case: Case, given: dict) -> dict:
    """Fill missing velocity/diameter and check shapes and that every centre is in the box."""
    position = np.asarray(given.get("position"), dtype=float)
    if position.ndim != 2 or position.shape[1] != 3 or len(position) == 0:
        raise CaseError("particles.position", f"shape {position.shape}", "must be an (n, 3) array with n >= 1")
    n = len(position)
    velocity = np.asarray(given.get("velocity", np.zeros((n, 3))), dtype=float)
    diameter = np.asarray(given.get("diameter", np.full(n, case.particles.diameter)), dtype=float)
    if velocity.shape != (n, 3):
        raise CaseError("particles.velocity", f"shape {velocity.shape}", f"must be ({n}, 3) like position")
    if diameter.shape != (n,) or not np.all(diameter > 0):
        raise CaseError("particles.diameter", f"shape {diameter.shape}", f"must be ({n},) and positive")
    L = np.asarray(case.box_length)
    outside = np.flatnonzero(np.any((position < 0) | (position > L), axis=1))
    if len(outside):
        i = int(outside[0])
        raise CaseError(f"particles.position[{i}]", position[i].tolist(), f"must lie inside the box [0, {L.tolist()}] m")
    if not np.all(np.isfinite(velocity)):
        raise CaseError("particles.velocity", "non-finite", "must be finite")
    return {"position": position, "velocity": velocity, "diameter": diameter}


def initial_particles(case: Case, given: dict | None = None) -> dict:
    if given is not None:
        return checked_particles(case, given)
    if case.particles.initial.kind == "file":
        return checked_particles(case, read_particle_file(case.particles.initial.file))
    return lattice_particles(case)
