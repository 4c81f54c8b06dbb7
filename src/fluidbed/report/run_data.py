"""Reading a run directory (docs/output-format.md): case parameters, snapshots, hook outputs."""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from ..analysis import storage
from ..analysis.correlations import cell_catchment_area
from ..analysis.grid import Grid
from ..physics.correlations import minimum_fluidization_velocity


@dataclass
class CaseParameters:
    """What the report needs from the case, with the paper's Table 1 values as defaults."""

    name: str
    gas_density: float
    gas_viscosity: float
    particle_density: float
    particle_diameter: float
    gravity: float
    initial_bed_height: float
    inlet_velocity: float
    minimum_fluidization_velocity: float
    catchment_area: float | None  # None: one cell's area (set once the grid is known)
    periodic: tuple | None
    friction: float = 0.0  # sliding friction of particle pairs (0: the paper's frictionless spheres)


def _get(table: dict, path: str, default):
    obj = table
    for key in path.split("."):
        if not isinstance(obj, dict) or key not in obj:
            return default
        obj = obj[key]
    return obj


def case_parameters(case: dict) -> CaseParameters:
    rho_f = float(_get(case, "gas.density", 1.13))
    mu = float(_get(case, "gas.viscosity", 1.77e-5))
    rho_p = float(_get(case, "particles.density", 3300.0))
    d_p = float(_get(case, "particles.diameter", 2.1e-4))
    g = float(_get(case, "physics.gravity", 9.81))
    u_mf = minimum_fluidization_velocity(d_p, rho_p, rho_f, mu, g)  # Eq. 22, as the paper
    u_in = _get(case, "gas.inlet_velocity", None)
    if u_in is None:
        u_in = float(_get(case, "gas.inlet_velocity_factor", 5.0)) * u_mf
    a0 = _get(case, "analysis.catchment_area", None)
    periodic = _get(case, "domain.periodic", None)
    return CaseParameters(
        name=str(_get(case, "name", "case")), gas_density=rho_f, gas_viscosity=mu,
        particle_density=rho_p, particle_diameter=d_p, gravity=g,
        initial_bed_height=float(_get(case, "particles.initial.height", 0.075)),
        inlet_velocity=float(u_in), minimum_fluidization_velocity=u_mf,
        catchment_area=None if a0 is None else float(a0),
        periodic=None if periodic is None else tuple(bool(p) for p in periodic),
        friction=float(_get(case, "particles.friction", 0.0)))


@dataclass
class Snapshot:
    path: Path
    time: float
    step: int
    grid: Grid | None
    position: np.ndarray
    velocity: np.ndarray
    fields: dict | None  # name -> array, only those present


def snapshot_paths(run_dir) -> list[Path]:
    return sorted((Path(run_dir) / "snapshots").glob("snapshot_*.h5"))


def read_snapshot(path, periodic=None) -> Snapshot:
    with h5py.File(path, "r") as f:
        grid = None
        if "grid" in f:
            a = f["grid"].attrs
            grid = Grid(lo=a["lo"], length=a["length"], cells=a["cells"],
                        periodic=periodic if periodic is not None else (False, True, True))
        fields = None
        if "fields" in f and len(f["fields"]):
            fields = {name: f["fields"][name][()] for name in f["fields"]}
        p = f["particles"]
        return Snapshot(path=Path(path), time=float(f.attrs["time"]), step=int(f.attrs["step"]),
                        grid=grid, position=p["position"][()], velocity=p["velocity"][()],
                        fields=fields)


def read_case(run_dir) -> dict:
    """The resolved case: case.toml, else the text stored in the first snapshot, else {}."""
    path = Path(run_dir) / "case.toml"
    if path.exists():
        return tomllib.loads(path.read_text())
    for snap in snapshot_paths(run_dir)[:1]:
        with h5py.File(snap, "r") as f:
            if "case" in f and "toml" in f["case"].attrs:
                text = f["case"].attrs["toml"]
                return tomllib.loads(text.decode() if isinstance(text, bytes) else str(text))
    return {}


def grid_from_case(case: dict, periodic=None) -> Grid | None:
    """The gas grid a case describes (its domain's length and cells, from the origin), for a
    directory that keeps a run's statistics without its snapshots; None without a domain."""
    length, cells = _get(case, "domain.length", None), _get(case, "domain.cells", None)
    if length is None or cells is None or not _get(case, "gas.enabled", True):
        return None
    dimension = int(_get(case, "domain.dimension", len(cells)))
    length, cells = list(length), list(cells)
    if dimension == 2:
        length, cells = length[:2] + [float(_get(case, "domain.thickness", 1.0))], cells[:2] + [1]
    return Grid(lo=(0.0, 0.0, 0.0), length=length, cells=cells,
                periodic=periodic if periodic is not None else (False, True, True))


def read_hook_outputs(run_dir) -> dict:
    """Whatever the analysis hooks wrote, keyed by file name without extension."""
    folder = Path(run_dir) / storage.ANALYSIS_FOLDER
    out = {}
    if not folder.is_dir():
        return out
    for name in (storage.PROFILES_FILE, storage.TRACERS_FILE, storage.BUBBLES_FILE,
                 storage.TRACKS_FILE):
        if (folder / name).exists():
            with np.load(folder / name) as data:
                out[Path(name).stem] = {k: data[k] for k in data.files}
    for name in (storage.BED_HEIGHT_FILE, storage.EVENTS_FILE):
        if (folder / name).exists():
            out[Path(name).stem] = storage.read_csv(folder / name)
    return out


def default_catchment_area(params: CaseParameters, grid: Grid) -> float:
    return params.catchment_area if params.catchment_area is not None else cell_catchment_area(
        grid.spacing, grid.dimension)

