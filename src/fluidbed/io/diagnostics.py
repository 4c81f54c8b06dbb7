"""The diagnostics time series (diagnostics.csv), appended as the run goes."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .atomic import write_text_atomic

COLUMNS = ("step", "time", "kinetic_energy", "max_overlap_ratio", "max_cfl")


class DiagnosticsFile:
    def __init__(self, path: Path):
        self.path = path
        if not path.exists():
            write_text_atomic(path, ",".join(COLUMNS) + "\n")

    def append(self, rows: dict) -> None:
        n = len(rows["step"])
        if n == 0:
            return
        lines = [f"{rows['step'][i]:d}," + ",".join(f"{rows[c][i]:.17g}" for c in COLUMNS[1:]) for i in range(n)]
        with open(self.path, "a") as f:
            f.write("\n".join(lines) + "\n")

    def truncate_after(self, step: int) -> None:
        """Drop rows after a step (a restart continues from a checkpoint taken there)."""
        lines = self.path.read_text().splitlines()
        kept = [lines[0]] + [ln for ln in lines[1:] if ln and int(ln.split(",", 1)[0]) <= step]
        write_text_atomic(self.path, "\n".join(kept) + "\n")


def read_diagnostics(path: str | Path) -> dict[str, np.ndarray]:
    data = np.genfromtxt(path, delimiter=",", names=True, ndmin=1)
    return {name: np.asarray(data[name]) for name in data.dtype.names}
