"""The diagnostics time series (diagnostics.csv), appended as the run goes."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .atomic import write_text_atomic

COLUMNS = ("step", "time", "kinetic_energy", "max_overlap_ratio", "max_cfl")
COUPLING_COLUMNS = ("step", "time", "pressure_drop", "bed_weight", "bed_height", "bed_volume_fraction",
                    "gas_kinetic_energy", "particle_kinetic_energy", "exchange_x", "exchange_y", "exchange_z",
                    "floor_hits")


class CsvSeries:
    """A CSV time series with a fixed header; the first column is the integer step."""

    def __init__(self, path: Path, columns=COLUMNS):
        self.path, self.columns = path, columns
        if not path.exists():
            write_text_atomic(path, ",".join(columns) + "\n")

    def append(self, rows: dict) -> None:
        """rows: column -> sequence (several rows) or scalar (one row)."""
        if np.isscalar(rows["step"]):
            rows = {k: [v] for k, v in rows.items()}
        n = len(rows["step"])
        if n == 0:
            return
        lines = [f"{int(rows['step'][i]):d}," + ",".join(f"{rows[c][i]:.17g}" for c in self.columns[1:]) for i in range(n)]
        with open(self.path, "a") as f:
            f.write("\n".join(lines) + "\n")

    def truncate_after(self, step: int) -> None:
        """Drop rows after a step (a restart continues from a checkpoint taken there)."""
        lines = self.path.read_text().splitlines()
        kept = [lines[0]] + [ln for ln in lines[1:] if ln and int(ln.split(",", 1)[0]) <= step]
        write_text_atomic(self.path, "\n".join(kept) + "\n")


DiagnosticsFile = CsvSeries


def read_diagnostics(path: str | Path) -> dict[str, np.ndarray]:
    data = np.genfromtxt(path, delimiter=",", names=True, ndmin=1)
    return {name: np.asarray(data[name]) for name in data.dtype.names}
