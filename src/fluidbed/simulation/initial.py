"""Initial particles: the paper's simple-cubic lattice, or explicit arrays / files."""

from __future__ import annotations

import csv
import zipfile
from pathlib import Path

import h5py
import numpy as np

from ..case import Case, CaseError
from ..case.resolve import PARTICLE_FILE_SUFFIXES
from ..case.size_distribution import draw_diameters
from .pair_search import pairs_within
from .random_packing import random_positions


# Lattice sites generated per chunk of this many, so that a rank keeping a share of a large bed
# never holds all of it.
LATTICE_CHUNK = 1 << 20


def lattice_particles(case: Case, keep=None) -> dict:
    """Simple-cubic sites at spacing s, centres at (i + 1/2) s from the bottom and the sides.
    With keep(position) -> mask, only the sites it keeps (a rank's own), with their ids (the
    site numbers of the whole lattice), built a chunk at a time: the same particles and jitter
    as the whole lattice, never all of it in memory. A size distribution gives each site a
    diameter, drawn a chunk at a time (stratified within the chunk, size_distribution.py)."""
    s = case.lattice_spacing
    nx, ny, nz = case.lattice_sites
    jitter = case.particles.initial.jitter
    sizes = case.sizes
    # displacements below half the gap keep every pair and the walls out of contact
    gap = s - sizes.largest - case.particles.force_range
    rng = np.random.default_rng(case.particles.initial.seed)  # drawn in site order, chunk after chunk
    parts, ids, diameters = [], [], []
    total = nx * ny * nz
    for first in range(0, total, LATTICE_CHUNK):
        site = np.arange(first, min(total, first + LATTICE_CHUNK), dtype=np.int64)
        i, rest = np.divmod(site, ny * nz)
        j, k = np.divmod(rest, nz)
        position = (np.stack([i, j, k], axis=1) + 0.5) * s
        if jitter > 0:
            position += rng.uniform(-1.0, 1.0, position.shape) * 0.5 * jitter * gap
        if case.dimension == 2:
            position[:, 2] = 0.5 * case.box_length[2]  # centred in the layer
        diameter = _site_diameters(case, first // LATTICE_CHUNK, len(site))
        if keep is not None:
            mask = keep(position)
            position, site, diameter = position[mask], site[mask], diameter[mask]
        parts.append(position)
        ids.append(site)
        diameters.append(diameter)
    position = np.concatenate(parts)
    n = len(position)
    out = {"position": position, "velocity": np.zeros((n, 3)), "diameter": np.concatenate(diameters)}
    if keep is not None:
        out["id"] = np.concatenate(ids)
    return out


def random_particles(case: Case, keep=None) -> dict:
    """The bed of particles.initial.kind = 'random' (random_packing.py): case.particle_count
    particles of the size distribution at random in [0, height]; built whole on every rank,
    each keeping its own."""
    n = case.particle_count
    diameter = _site_diameters(case, 0, n)
    rng = np.random.default_rng(case.particles.initial.seed)
    position = random_positions(case, diameter, rng)
    out = {"position": position, "velocity": np.zeros((n, 3)), "diameter": diameter}
    if keep is not None:
        mask = keep(position)
        out = {**{k: v[mask] for k, v in out.items()}, "id": np.flatnonzero(mask).astype(np.int64)}
    return out


def _site_diameters(case: Case, chunk: int, count: int) -> np.ndarray:
    """The diameters of one chunk of lattice sites: the case's one size, or draws of its size
    distribution (a generator per chunk, so a rank building only its share draws the same)."""
    sizes = case.sizes
    if sizes.smallest == sizes.largest:
        return np.full(count, case.particles.diameter)
    rng = np.random.default_rng([case.particles.size_distribution.seed, chunk])
    return draw_diameters(sizes, count, rng)


FILE_KEY = "particles.initial.file"
ARRAYS = ("position", "velocity", "diameter")
CSV_COLUMNS = {"position": ("x", "y", "z"), "velocity": ("u", "v", "w"), "diameter": ("diameter",)}
# Centres closer than this fraction of the contact distance r_a + r_b are refused: the spring
# would fling them apart (or, at one point, find no direction to push along).
MIN_CENTRE_DISTANCE = 0.5


def _file_error(path: Path, allowed: str) -> CaseError:
    return CaseError(FILE_KEY, str(path), allowed)


def _as_float(path: Path, name: str, values) -> np.ndarray:
    try:
        return np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise _file_error(path, f"array '{name}' must hold numbers") from None


def _read_npz(path: Path) -> dict:
    if not zipfile.is_zipfile(path):
        raise _file_error(path, "is not an .npz archive (numpy.savez)")
    try:
        with np.load(path, allow_pickle=False) as f:
            return {k: _as_float(path, k, f[k]) for k in ARRAYS if k in f.files}
    except (OSError, ValueError, zipfile.BadZipFile) as err:
        raise _file_error(path, f"cannot be read as an .npz archive: {err}") from None


def _read_h5(path: Path) -> dict:
    try:
        f = h5py.File(path, "r")
    except OSError:
        raise _file_error(path, "is not an HDF5 file") from None
    with f:
        group = f.get("particles")
        if not isinstance(group, h5py.Group):
            raise _file_error(path, "has no 'particles' group (a fluidbed snapshot has one)")
        return {k: _as_float(path, k, group[k][...]) for k in ARRAYS if k in group}


def _csv_rows(path: Path) -> tuple[list[str], list[list[float]]]:
    """Header and numeric rows; the error names the line (1 is the header) and the column."""
    try:
        with open(path, newline="", encoding="utf-8-sig") as f:
            lines = [(number, row) for number, row in enumerate(csv.reader(f), start=1) if row]
    except UnicodeDecodeError as err:
        raise _file_error(path, f"is not UTF-8 text: byte offset {err.start}") from None
    except csv.Error as err:
        raise _file_error(path, f"is not valid CSV: {err}") from None
    if not lines:
        raise _file_error(path, "is empty: needs a header x,y,z[,u,v,w][,diameter] and one row per particle")
    header = [name.strip() for name in lines[0][1]]
    return header, [_csv_numbers(path, number, header, row) for number, row in lines[1:]]


def _csv_numbers(path: Path, number: int, header: list[str], row: list[str]) -> list[float]:
    if len(row) != len(header):
        raise _file_error(path, f"line {number} has {len(row)} values, the header {len(header)}")
    values = []
    for name, cell in zip(header, row):
        try:
            values.append(float(cell))
        except ValueError:
            raise _file_error(path, f"line {number}, column '{name}': {cell.strip()!r} is not a number") from None
    return values


def _read_csv(path: Path) -> dict:
    header, rows = _csv_rows(path)
    known = [c for cols in CSV_COLUMNS.values() for c in cols]
    for name in header:
        if name not in known:
            raise _file_error(path, f"column '{name}' is not one of {', '.join(known)}")
    if len(set(header)) != len(header):
        raise _file_error(path, f"names a column twice: {', '.join(header)}")
    if not rows:
        raise _file_error(path, "has a header but no particle rows")
    table = np.array(rows)
    out = {}
    for name, columns in CSV_COLUMNS.items():
        present = [c for c in columns if c in header]
        if (present and len(present) < len(columns)) or (name == "position" and not present):
            raise _file_error(path, f"needs the columns {', '.join(columns)} together (header: {', '.join(header)})")
        if present:
            values = table[:, [header.index(c) for c in columns]]
            out[name] = values[:, 0] if name == "diameter" else values
    return out


READERS = {".npz": _read_npz, ".h5": _read_h5, ".hdf5": _read_h5, ".csv": _read_csv}


def read_particle_file(path: str | Path) -> dict:
    """position (n, 3) [, velocity (n, 3)] [, diameter (n,)] from .npz, .csv or a snapshot .h5;
    a file that cannot be read so gives one CaseError naming it."""
    path = Path(path)
    reader = READERS.get(path.suffix.lower())
    if reader is None:
        raise _file_error(path, f"must end in {', '.join(PARTICLE_FILE_SUFFIXES)}")
    try:
        data = reader(path)
    except OSError as err:
        raise _file_error(path, f"cannot be read: {err.strerror or err}") from None
    if "position" not in data:
        raise _file_error(path, f"holds no 'position' array (found: {', '.join(data) or 'none'})")
    return data


def _given_array(given: dict, name: str, default) -> np.ndarray:
    try:
        return np.asarray(given[name] if name in given else default(), dtype=float)
    except (TypeError, ValueError):
        raise CaseError(f"particles.{name}", type(given[name]).__name__, "must be an array of numbers") from None


def _first_bad(name: str, values: np.ndarray, bad: np.ndarray, allowed: str) -> None:
    rows = np.flatnonzero(bad.reshape(len(values), -1).any(axis=1))
    if len(rows):
        i = int(rows[0])
        raise CaseError(f"particles.{name}[{i}]", values[i].tolist(), allowed)


def _check_overlaps(position: np.ndarray, diameter: np.ndarray, length: np.ndarray, periodic) -> None:
    """No two centres closer than MIN_CENTRE_DISTANCE (r_a + r_b), periodic images included."""
    reach = MIN_CENTRE_DISTANCE * float(diameter.max())
    pairs, distance = pairs_within(position, reach, np.zeros(3), length, periodic)
    if not len(pairs):
        return
    limit = MIN_CENTRE_DISTANCE * 0.5 * (diameter[pairs[:, 0]] + diameter[pairs[:, 1]])
    close = np.flatnonzero(distance < limit)
    if len(close):
        first = close[np.lexsort((pairs[close, 1], pairs[close, 0]))[0]]  # query_pairs gives i < j
        i, j = (int(k) for k in pairs[first])
        raise CaseError(f"particles.position[{i}]", position[i].tolist(),
                        f"is {distance[first]:.3g} m from particles.position[{j}]: centres must be at least "
                        f"{MIN_CENTRE_DISTANCE:g} (r_a + r_b) = {limit[first]:.3g} m apart, or the contact force "
                        "cannot separate them")


def checked_particles(case: Case, given: dict) -> dict:
    """Fill missing velocity/diameter and check shapes, finite values, that every centre is in
    the box and that no two centres (nearly) coincide."""
    if "position" not in given:
        raise CaseError("particles.position", None, "is required: an (n, 3) array of centres")
    position = _given_array(given, "position", None)
    if position.ndim != 2 or position.shape[1] != 3 or len(position) == 0:
        raise CaseError("particles.position", f"shape {position.shape}", "must be an (n, 3) array with n >= 1")
    n = len(position)
    velocity = _given_array(given, "velocity", lambda: np.zeros((n, 3)))
    diameter = _given_array(given, "diameter", lambda: _site_diameters(case, 0, n))
    if velocity.shape != (n, 3):
        raise CaseError("particles.velocity", f"shape {velocity.shape}", f"must be ({n}, 3) like position")
    if diameter.shape != (n,):
        raise CaseError("particles.diameter", f"shape {diameter.shape}", f"must be ({n},), one per particle")
    for name, values in (("position", position), ("velocity", velocity), ("diameter", diameter)):
        _first_bad(name, values, ~np.isfinite(values), "must be finite")
    _first_bad("diameter", diameter, diameter <= 0, "must be > 0")
    L = np.asarray(case.box_length)
    _first_bad("position", position, (position < 0) | (position > L), f"must lie inside the box [0, {L.tolist()}] m")
    _check_overlaps(position, diameter, L, case.periodic)
    return {"position": position, "velocity": velocity, "diameter": diameter}


def initial_particles(case: Case, given: dict | None = None, keep=None) -> dict:
    """The case's initial particles; with keep(position) -> mask, only those it keeps, with
    their global ids under "id" (a lattice is then built a chunk at a time)."""
    if given is None and case.particles.initial.kind == "random":
        return random_particles(case, keep)
    if given is None and case.particles.initial.kind != "file":
        return lattice_particles(case, keep)
    particles = checked_particles(case, given if given is not None else read_particle_file(case.particles.initial.file))
    if keep is not None:
        mask = keep(particles["position"])
        particles = {**{k: v[mask] for k, v in particles.items()}, "id": np.flatnonzero(mask).astype(np.int64)}
    return particles
