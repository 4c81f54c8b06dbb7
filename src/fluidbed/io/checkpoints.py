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
    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w") as f:
            f.attrs["format"] = FORMAT
            f.attrs["case_toml"] = case_toml
            for name in SCALARS:
                f.attrs[name] = state[name]
            for name in ARRAYS:
                f.create_dataset(name, data=np.ascontiguousarray(state[name]))


def read_checkpoint(path: str | Path) -> tuple[dict, str]:
    with h5py.File(path, "r") as f:
        if f.attrs.get("format") != FORMAT:
            raise ValueError(f"{path} is not a fluidbed checkpoint")
        state = {name: f.attrs[name].item() for name in SCALARS}
        state.update({name: f[name][...] for name in ARRAYS})
        return state, str(f.attrs["case_toml"])


def latest_checkpoint(run_dir: str | Path) -> Path | None:
    found = sorted((Path(run_dir) / "checkpoints").glob("checkpoint_*.h5"))
    return found[-1] if found else None
