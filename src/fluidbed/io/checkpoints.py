"""Checkpoints: the complete solver state in storage order, so a restart continues
bit-for-bit as if the run had never stopped."""

from __future__ import annotations

import contextlib
from pathlib import Path

import h5py
import numpy as np

from .atomic import atomic_path
from .ranked_file import Share, check_parts, write_ranked

FORMAT = "fluidbed-checkpoint-1"
ARRAYS = ("position", "velocity", "force", "radius", "inverse_mass", "id")
# Per-particle rows of a frictional run (spins, torques, the walls' springs; with rolling
# resistance the walls' rolling springs), present only there.
FRICTION_ARRAYS = ("angular_velocity", "torque", "wall_shear")
ROLLING_ARRAYS = ("wall_roll",)
ROTATION_ARRAYS = FRICTION_ARRAYS + ROLLING_ARRAYS
SCALARS = ("time", "step", "displacement_bound", "steps_since_sort")
# On several ranks each row also carries its place in the common storage order (ascending).
ORDER_KEY = "order_key"


def checkpoint_name(step: int) -> str:
    return f"checkpoint_{step:09d}.h5"


def write_checkpoint(path: Path, state: dict, case_toml: str) -> None:
    """One process's checkpoint. Arrays become datasets and numbers attributes; ARRAYS and SCALARS must be present and
    finite (CheckpointError otherwise: a state that cannot be continued is never saved). A bad
    file already at the path is kept beside it as NAME.corrupt."""
    _check_complete(path, state)
    if path.exists():
        _keep_if_corrupt(path)
    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w") as f:
            f.attrs["format"] = FORMAT
            f.attrs["case_toml"] = case_toml
            for name, value in state.items():
                if isinstance(value, np.ndarray):
                    f.create_dataset(name, data=np.ascontiguousarray(value))
                else:
                    f.attrs[name] = value


def write_checkpoint_ranks(ranks, path: Path, rows: dict, blocks: dict[str, Share], values: dict,
                           case_toml: str) -> None:
    """The checkpoint of several ranks, written by all at once (ranked_file.py): each rank's
    particle rows (ARRAYS and ORDER_KEY; arrays, or functions that make them, one at a time)
    and gas blocks in a part of its own; rank 0 writes the index with the scalars `values`
    (numbers as attributes, arrays as datasets). The index also holds each part's row count and
    the bounding box of its centres, so that a restart on any rank count reads only the parts
    near each rank's block (read_checkpoint_share)."""
    path = Path(path)
    position = Share(rows["position"]).array()
    bounds = (np.stack([position.min(axis=0), position.max(axis=0)]) if len(position)
              else np.full((2, 3), np.nan))
    count = len(position)
    del position

    def index_extras(f):
        f.attrs["format"] = FORMAT
        f.attrs["case_toml"] = case_toml
        for name, value in values.items():
            if isinstance(value, np.ndarray):
                f.create_dataset(name, data=value)
            else:
                f.attrs[name] = value

    def check():
        missing = [k for k in (*ARRAYS, ORDER_KEY) if k not in rows] + [k for k in SCALARS if k not in values]
        if missing:
            raise CheckpointError(f"{path} lacks {', '.join(missing)}")
        if path.exists() and ranks.root:
            _keep_if_corrupt(path)

    def check_array(name, array):
        if name in ARRAYS and not np.all(np.isfinite(array)):
            raise CheckpointError(f"{path} holds non-finite {name}")

    shares = {name: Share(value) for name, value in rows.items()}
    write_ranked(ranks, path, {**shares, **blocks}, index_extras, check=check, check_array=check_array,
                 part_attrs={"rows": count, "bounds": bounds})


class CheckpointError(ValueError):
    """A checkpoint file that cannot be restarted from (truncated, empty, foreign, incomplete)."""


def read_checkpoint(path: str | Path) -> tuple[dict, str]:
    """The state and the resolved case TOML; CheckpointError when the file is not a complete
    fluidbed checkpoint."""
    with _opened(path) as f:
        state, case_toml = _header(path, f)
        state.update({name: f[name][...] for name in f})
    if ORDER_KEY in state:  # written by several ranks: rows in the common storage order, as one process keeps them
        order = np.argsort(state.pop(ORDER_KEY), kind="stable")
        state.update({name: state[name][order] for name in (*ARRAYS, *ROTATION_ARRAYS) if name in state})
    _check_complete(path, state)
    return state, case_toml


def _header(path, f: h5py.File) -> tuple[dict, str]:
    """The scalars (attributes) and the case of an open checkpoint, after checking its tag and
    its parts."""
    if f.attrs.get("format") != FORMAT:
        raise CheckpointError(f"{path} is not a fluidbed checkpoint (no format tag {FORMAT!r})")
    try:
        check_parts(f)
    except OSError as err:
        raise CheckpointError(str(err)) from None
    state = {name: value.item() if hasattr(value, "item") else value
             for name, value in f.attrs.items()
             if name not in ("format", "case_toml", "parts") and not name.startswith("part_")}
    return state, str(f.attrs["case_toml"])


def check_checkpoint(path: str | Path) -> str:
    """The case TOML of a checkpoint whose structure is complete (tag, parts, one row per
    particle in every array), without reading its arrays; CheckpointError otherwise."""
    with _opened(path) as f:
        state, case_toml = _header(path, f)
        missing = [k for k in (*ARRAYS, *SCALARS) if k not in state and k not in f]
        if missing:
            raise CheckpointError(f"{path} lacks {', '.join(missing)}")
        uneven = [k for k in ARRAYS if len(f[k]) != len(f["id"])]
        if uneven:
            raise CheckpointError(f"{path}: {', '.join(uneven)} do not have one row per particle ({len(f['id'])})")
    return case_toml


@contextlib.contextmanager
def _opened(path):
    """The checkpoint file open for reading; a file that cannot be read raises CheckpointError."""
    try:
        with h5py.File(path, "r") as f:
            yield f
    except CheckpointError:
        raise
    except (OSError, KeyError, ValueError) as err:
        raise CheckpointError(f"{path} cannot be read ({err})") from None


class LazyArray:
    """A checkpoint's dataset read only where it is indexed: each rank takes its block."""

    def __init__(self, path, name: str, shape: tuple):
        self.path, self.name, self.shape = path, name, shape

    def __getitem__(self, index):
        with h5py.File(self.path, "r") as f:
            return f[self.name][index]


# Rows read at once by a restart on several ranks: the whole checkpoint never passes through
# one rank's memory, only its own rows and one chunk of the others.
CHUNK_ROWS = 1 << 20


def read_checkpoint_share(path: str | Path, wanted, owned=None) -> tuple[dict, int]:
    """For a restart on several ranks: the scalars; the particle rows of the parts whose
    bounding box wanted(bounds) accepts (every row of a file one process wrote), read in chunks
    and kept where owned(position) is true (all, without owned), with their ORDER_KEY (the row,
    for a file one process wrote); and every other array as a LazyArray. Returns the state and
    the whole checkpoint's particle count."""
    with _opened(path) as f:
        state, _ = _header(path, f)
        count = len(f["id"])
        state.update(_owned_rows(f, _selected_rows(f, wanted, count), owned))
        for name in f:
            if name not in state:
                state[name] = f[name][...] if f[name].ndim <= 1 else LazyArray(path, name, f[name].shape)
    _check_finite(path, state)
    return state, count


def _owned_rows(f: h5py.File, selected: list[slice], owned) -> dict:
    names = (*ARRAYS, *(name for name in ROTATION_ARRAYS if name in f))
    pieces = {name: [] for name in (*names, ORDER_KEY)}
    for rows in selected:
        for start in range(rows.start, rows.stop, CHUNK_ROWS):
            chunk = slice(start, min(start + CHUNK_ROWS, rows.stop))
            position = f["position"][chunk]
            keep = owned(position) if owned is not None else slice(None)
            for name in names:
                pieces[name].append((position if name == "position" else f[name][chunk])[keep])
            key = f[ORDER_KEY][chunk] if ORDER_KEY in f else np.arange(chunk.start, chunk.stop, dtype=np.int64)
            pieces[ORDER_KEY].append(key[keep])
    out = {}
    for name in list(pieces):
        out[name] = np.concatenate(pieces.pop(name)) if selected else _empty(f, name)
    return out


def _empty(f: h5py.File, name: str) -> np.ndarray:
    if name in f:
        return f[name][:0]
    return np.zeros(0, np.int64)


def _selected_rows(f: h5py.File, wanted, count: int) -> list[slice]:
    if "part_rows" not in f.attrs:
        return [slice(0, count)]
    ends = np.cumsum(f.attrs["part_rows"])
    return [slice(int(end - n), int(end)) for end, n, bounds in zip(ends, f.attrs["part_rows"], f.attrs["part_bounds"])
            if n and wanted(bounds)]


def _check_complete(path, state: dict) -> None:
    missing = [k for k in (*ARRAYS, *SCALARS) if k not in state]
    if missing:
        raise CheckpointError(f"{path} lacks {', '.join(missing)}")
    count = len(state["id"])
    uneven = [k for k in ARRAYS if len(state[k]) != count]
    if uneven:
        raise CheckpointError(f"{path}: {', '.join(uneven)} do not have one row per particle ({count})")
    _check_finite(path, state)


def _check_finite(path, state: dict) -> None:
    bad = [k for k in ARRAYS if not np.all(np.isfinite(state[k]))]
    if bad:
        raise CheckpointError(f"{path} holds non-finite {', '.join(bad)}")


def _keep_if_corrupt(path: Path) -> None:
    try:
        read_checkpoint(path)
    except CheckpointError:
        path.replace(path.with_name(path.name + ".corrupt"))


def list_checkpoints(run_dir: str | Path) -> list[Path]:
    """Checkpoint files of a run, oldest first."""
    return sorted((Path(run_dir) / "checkpoints").glob("checkpoint_*.h5"))


def latest_checkpoint(run_dir: str | Path) -> Path | None:
    found = list_checkpoints(run_dir)
    return found[-1] if found else None


def latest_valid_checkpoint(run_dir: str | Path, read_arrays: bool = True) -> tuple[Path, dict | None, str, list[str]] | None:
    """The newest checkpoint that reads back complete: (path, state, case TOML, why each newer
    one was passed over). None when there is none. Bad files are left where they are. Without
    read_arrays only the structure is checked, and the state is None (several ranks: each reads
    its own rows and checks them)."""
    passed_over: list[str] = []
    for path in reversed(list_checkpoints(run_dir)):
        try:
            state, case_toml = read_checkpoint(path) if read_arrays else (None, check_checkpoint(path))
        except CheckpointError as err:
            passed_over.append(str(err))
            continue
        return path, state, case_toml, passed_over
    return None
