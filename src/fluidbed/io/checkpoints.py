"""Checkpoints: the complete solver state in storage order, so a restart continues
bit-for-bit as if the run had never stopped."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np

from .atomic import atomic_path

FORMAT = "fluidbed-checkpoint-1"
ARRAYS = ("position", "velocity", "force", "radius", "inverse_mass", "id")
SCALARS = ("time", "step", "displacement_bound", "steps_since_sort")


def checkpoint_name(step: int) -> str:
    return f"checkpoint_{step:09d}.h5"


def write_checkpoint(path: Path, state: dict, case_toml: str) -> None:
    """Arrays become datasets and numbers attributes; ARRAYS and SCALARS must be present and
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


class CheckpointError(ValueError):
    """A checkpoint file that cannot be restarted from (truncated, empty, foreign, incomplete)."""


def read_checkpoint(path: str | Path) -> tuple[dict, str]:
    """The state and the resolved case TOML; CheckpointError when the file is not a complete
    fluidbed checkpoint."""
    try:
        with h5py.File(path, "r") as f:
            if f.attrs.get("format") != FORMAT:
                raise CheckpointError(f"{path} is not a fluidbed checkpoint (no format tag {FORMAT!r})")
            state = {name: value.item() if hasattr(value, "item") else value
                     for name, value in f.attrs.items() if name not in ("format", "case_toml")}
            state.update({name: f[name][...] for name in f})
            case_toml = str(f.attrs["case_toml"])
    except CheckpointError:
        raise
    except (OSError, KeyError, ValueError) as err:
        raise CheckpointError(f"{path} cannot be read ({err})") from None
    _check_complete(path, state)
    return state, case_toml


def _check_complete(path, state: dict) -> None:
    missing = [k for k in (*ARRAYS, *SCALARS) if k not in state]
    if missing:
        raise CheckpointError(f"{path} lacks {', '.join(missing)}")
    count = len(state["id"])
    uneven = [k for k in ARRAYS if len(state[k]) != count]
    if uneven:
        raise CheckpointError(f"{path}: {', '.join(uneven)} do not have one row per particle ({count})")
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


def latest_valid_checkpoint(run_dir: str | Path) -> tuple[Path, dict, str, list[str]] | None:
    """The newest checkpoint that reads back complete: (path, state, case TOML, why each newer
    one was passed over). None when there is none. Bad files are left where they are."""
    passed_over: list[str] = []
    for path in reversed(list_checkpoints(run_dir)):
        try:
            state, case_toml = read_checkpoint(path)
        except CheckpointError as err:
            passed_over.append(str(err))
            continue
        return path, state, case_toml, passed_over
    return None
