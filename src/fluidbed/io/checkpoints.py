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
    """Arrays become datasets and numbers attributes; ARRAYS and SCALARS must be present."""
    missing = [k for k in (*ARRAYS, *SCALARS) if k not in state]
    if missing:
        raise KeyError(f"checkpoint state lacks {missing}")
    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w") as f:
            f.attrs["format"] = FORMAT
            f.attrs["case_toml"] = case_toml
            for name, value in state.items():
                if isinstance(value, np.ndarray):
                    f.create_dataset(name, data=np.ascontiguousarray(value))
                else:
                    f.attrs[name] = value


def read_checkpoint(path: str | Path) -> tuple[dict, str]:
    with h5py.File(path, "r") as f:
        if f.attrs.get("format") != FORMAT:
            raise ValueError(f"{path} is not a fluidbed checkpoint")
        state = {name: value.item() if hasattr(value, "item") else value
                 for name, value in f.attrs.items() if name not in ("format", "case_toml")}
        state.update({name: f[name][...] for name in f})
        return state, str(f.attrs["case_toml"])


def latest_checkpoint(run_dir: str | Path) -> Path | None:
    found = sorted((Path(run_dir) / "checkpoints").glob("checkpoint_*.h5"))
    return found[-1] if found else None
