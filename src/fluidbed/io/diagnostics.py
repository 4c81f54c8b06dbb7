"""The diagnostics time series (diagnostics.csv), appended as the run goes."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .atomic import write_text_atomic

COLUMNS = ("step", "time", "kinetic_energy", "max_overlap_ratio", "max_cfl")
COUPLING_COLUMNS = ("step", "time", "pressure_drop", "bed_weight", "bed_height", "bed_volume_fraction",
                    "gas_kinetic_energy", "particle_kinetic_energy", "exchange_x", "exchange_y", "exchange_z",
                    "floor_hits", "gas_cfl")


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

    def truncate_after(self, step: int) -> int:
        """Keep the complete rows up to a step (a restart continues from a checkpoint taken
        there); a row torn by a crash, or one of a later step, goes. Returns the rows dropped."""
        lines = self.path.read_text(errors="replace").splitlines()
        # a file of an earlier version has fewer columns, the first ones: its rows get NaN for the new
        header = lines[0].split(",") if lines else []
        width = len(header) if header == list(self.columns[:len(header)]) and header else len(self.columns)
        padding = ",nan" * (len(self.columns) - width)
        kept = [ln + padding for ln in lines[1:] if self._complete_row(ln, step, width)]
        write_text_atomic(self.path, "\n".join([",".join(self.columns), *kept]) + "\n")
        return max(0, len(lines) - 1) - len(kept)

    def _complete_row(self, line: str, last_step: int, width: int) -> bool:
        fields = line.split(",")
        if len(fields) != width:
            return False
        try:
            step = int(fields[0])
            [float(v) for v in fields[1:]]
        except ValueError:
            return False
        return step <= last_step


def read_diagnostics(path: str | Path) -> dict[str, np.ndarray]:
    data = np.genfromtxt(path, delimiter=",", names=True, ndmin=1)
    return {name: np.asarray(data[name]) for name in data.dtype.names}
