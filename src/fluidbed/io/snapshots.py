"""Particle (and, when present, gas field) snapshots: one HDF5 file per output time plus an
XDMF time series that ParaView opens directly (docs/output-format.md)."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np

from .atomic import atomic_path, write_text_atomic
from .ranked_file import Share, check_parts, write_ranked

FORMAT = "fluidbed-snapshot-1"


def snapshot_name(step: int) -> str:
    return f"snapshot_{step:09d}.h5"


PARTICLE_ARRAYS = ("position", "velocity", "diameter", "id")
# Written when the run has them: the spin of frictional particles [rad/s], (n, 3).
OPTIONAL_PARTICLE_ARRAYS = ("angular_velocity",)


def _paraview_layout(value: np.ndarray) -> np.ndarray:
    """The same field with x fastest, for XDMF readers."""
    return np.transpose(value, (2, 1, 0, 3) if value.ndim == 4 else (2, 1, 0))


def _write_header(f: h5py.File, time: float, step: int, case_toml: str, grid: dict) -> None:
    f.attrs["time"] = time
    f.attrs["step"] = step
    f.attrs["format"] = FORMAT
    f.create_group("case").attrs["toml"] = case_toml
    gg = f.create_group("grid")
    for name in ("lo", "length", "cells"):
        gg.attrs[name] = np.asarray(grid[name])


def write_snapshot(path: Path, *, time: float, step: int, case_toml: str, particles: dict,
                   grid: dict, fields: dict | None = None) -> None:
    """particles: position, velocity (n, 3), diameter, id (n,); grid: lo, length, cells."""
    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w") as f:
            _write_header(f, time, step, case_toml, grid)
            for name in (*PARTICLE_ARRAYS, *(n for n in OPTIONAL_PARTICLE_ARRAYS if n in particles)):
                f.create_dataset(f"particles/{name}", data=np.ascontiguousarray(particles[name]))
            for name, value in (fields or {}).items():
                f.create_dataset(f"fields/{name}", data=np.ascontiguousarray(value))
                f.create_dataset(f"paraview/{name}", data=np.ascontiguousarray(_paraview_layout(value)))


def write_snapshot_ranks(ranks, path: Path, *, time: float, step: int, case_toml: str, particles: dict,
                         grid: dict, fields: dict, first_cell) -> int:
    """The snapshot of several ranks, written by all at once (ranked_file.py): each rank's
    particles (rows: arrays, or functions that make them, one at a time) and field blocks (its
    cells, from first_cell) in a part of its own, one index of whole arrays. Returns the
    particle count (collective)."""
    shares = {f"particles/{name}": Share(particles[name]) for name in PARTICLE_ARRAYS}
    shares.update({f"particles/{name}": Share(particles[name]) for name in OPTIONAL_PARTICLE_ARRAYS if name in particles})
    cells = tuple(int(c) for c in grid["cells"])
    for name, block in fields.items():
        vector = (3,) if block.ndim == 4 else ()
        shares[f"fields/{name}"] = Share(block, (*first_cell, 0)[:block.ndim], (*cells, *vector))
        shares[f"paraview/{name}"] = Share(_paraview_layout(block), (*first_cell[::-1], 0)[:block.ndim],
                                           (*cells[::-1], *vector))
    shapes = write_ranked(ranks, path, shares, lambda f: _write_header(f, time, step, case_toml, grid))
    return shapes["particles/id"][0]


def read_snapshot(path: str | Path) -> dict:
    with h5py.File(path, "r") as f:
        check_parts(f)
        out = {"time": float(f.attrs["time"]), "step": int(f.attrs["step"]),
               "case_toml": f["case"].attrs["toml"],
               "particles": {k: f["particles"][k][...] for k in f["particles"]},
               "grid": {k: np.asarray(v) for k, v in f["grid"].attrs.items()},
               "fields": {k: f["fields"][k][...] for k in f["fields"]} if "fields" in f else {}}
    return out


def snapshot_info(path: str | Path) -> dict:
    """time, step, particle count, grid and field names of a snapshot, without reading arrays."""
    with h5py.File(path, "r") as f:
        check_parts(f)
        return {"time": float(f.attrs["time"]), "step": int(f.attrs["step"]),
                "count": int(f["particles/id"].shape[0]),
                "grid": {k: np.asarray(v) for k, v in f["grid"].attrs.items()},
                "fields": sorted(f["fields"]) if "fields" in f else []}


def _xdmf_gas_grid(name: str, grid: dict, field_names: list[str]) -> str:
    """Cell data on a uniform mesh. XDMF lists dimensions, origin and spacing slowest axis first
    (z, y, x), with x fastest: the /paraview copies are stored in that order."""
    nx, ny, nz = (int(c) for c in grid["cells"])
    dx, dy, dz = (float(L) / int(c) for L, c in zip(grid["length"], grid["cells"]))
    ox, oy, oz = (float(v) for v in grid["lo"])
    attrs = ""
    for field in field_names:
        vector = field == "velocity"
        dims = f"{nz} {ny} {nx} 3" if vector else f"{nz} {ny} {nx}"
        attrs += (f'        <Attribute Name="gas_{field}" AttributeType="{"Vector" if vector else "Scalar"}" Center="Cell">\n'
                  f'          <DataItem Dimensions="{dims}" NumberType="Float" Precision="8" Format="HDF">'
                  f"snapshots/{name}:/paraview/{field}</DataItem>\n        </Attribute>\n")
    return (f'      <Grid Name="gas" GridType="Uniform">\n'
            f'        <Topology TopologyType="3DCoRectMesh" Dimensions="{nz + 1} {ny + 1} {nx + 1}"/>\n'
            f'        <Geometry GeometryType="ORIGIN_DXDYDZ">\n'
            f'          <DataItem Dimensions="3" NumberType="Float" Format="XML">{oz:.12g} {oy:.12g} {ox:.12g}</DataItem>\n'
            f'          <DataItem Dimensions="3" NumberType="Float" Format="XML">{dz:.12g} {dy:.12g} {dx:.12g}</DataItem>\n'
            f"        </Geometry>\n{attrs}      </Grid>\n")


def _xdmf_grid(name: str, time: float, n: int, vectors=()) -> str:
    def attr(label: str, dataset: str, kind: str, dims: str) -> str:
        return (f'        <Attribute Name="{label}" AttributeType="{kind}" Center="Node">\n'
                f'          <DataItem Dimensions="{dims}" NumberType="Float" Precision="8" Format="HDF">'
                f"snapshots/{name}:/particles/{dataset}</DataItem>\n        </Attribute>\n")
    return (f'      <Grid Name="particles" GridType="Uniform">\n'
            f'        <Time Value="{time:.12g}"/>\n'
            f'        <Topology TopologyType="Polyvertex" NumberOfElements="{n}"/>\n'
            f'        <Geometry GeometryType="XYZ">\n'
            f'          <DataItem Dimensions="{n} 3" NumberType="Float" Precision="8" Format="HDF">'
            f"snapshots/{name}:/particles/position</DataItem>\n        </Geometry>\n"
            + attr("velocity", "velocity", "Vector", f"{n} 3")
            + "".join(attr(v, v, "Vector", f"{n} 3") for v in vectors)
            + attr("diameter", "diameter", "Scalar", f"{n}")
            + "      </Grid>\n")


def _xdmf_step(name: str, time: float, n: int, grid: dict | None, field_names, vectors=()) -> str:
    if not field_names:
        return _xdmf_grid(name, time, n, vectors)
    particles = _xdmf_grid(name, time, n, vectors).replace(f'        <Time Value="{time:.12g}"/>\n', "")
    return (f'      <Grid Name="step" GridType="Collection" CollectionType="Spatial">\n'
            f'        <Time Value="{time:.12g}"/>\n{particles}{_xdmf_gas_grid(name, grid, field_names)}      </Grid>\n')


def write_xdmf(run_dir: Path, entries: list[tuple], particle_vectors=()) -> None:
    """Rewrite snapshots.xdmf from (file name, time, particle count[, grid, field names]) per
    snapshot: particles as points (with the OPTIONAL_PARTICLE_ARRAYS named in particle_vectors)
    and, when present, the gas fields on the grid."""
    grids = "".join(_xdmf_step(*e, particle_vectors) if len(e) > 3 else _xdmf_grid(*e, particle_vectors)
                    for e in entries)
    text = ('<?xml version="1.0" ?>\n<Xdmf Version="3.0">\n  <Domain>\n'
            '    <Grid Name="particles over time" GridType="Collection" CollectionType="Temporal">\n'
            f"{grids}    </Grid>\n  </Domain>\n</Xdmf>\n")
    write_text_atomic(run_dir / "snapshots.xdmf", text)


def list_snapshots(run_dir: str | Path) -> list[Path]:
    return sorted((Path(run_dir) / "snapshots").glob("snapshot_*.h5"))
