"""Long-run statistics of one bed on one process and on two ranks: the bed height (§5.2) and
the mean gas-fraction profile along the height, each with its batch-means error. The runs
differ from the first steps on by round-off only, which the bed's chaos grows until they are
two independent realisations of the same flow; their statistics must then agree within their
sampling errors.

    python validation/ranks_statistics.py OUT_DIR [CASE] [END_TIME] [START_TIME] [--set KEY=VALUE ...]

Runs `fluidbed run CASE` on 1 process and under `mpirun -np 2`, then writes
OUT_DIR/ranks_statistics.json and prints the comparison.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np

BATCHES = 10


def batch_mean(series: np.ndarray) -> tuple[float, float]:
    """The mean and its standard error from BATCHES consecutive batches (correlated samples)."""
    usable = len(series) // BATCHES * BATCHES
    means = series[:usable].reshape(BATCHES, -1).mean(axis=1)
    return float(series.mean()), float(means.std(ddof=1) / np.sqrt(BATCHES))


def run(out: Path, ranks: int, case: str, end_time: float, settings: list[str]) -> None:
    command = [sys.executable, "-m", "fluidbed.cli", "run", case, "--out", str(out), "--overwrite",
               "--set", f"time.end_time={end_time}", *settings]
    if ranks > 1:
        command = ["mpirun", "--allow-run-as-root", "-np", str(ranks), "-x", "OMP_NUM_THREADS=1", *command]
    subprocess.run(command, check=True)


def statistics(run_dir: Path, start_time: float) -> dict:
    rows = np.genfromtxt(run_dir / "coupling.csv", delimiter=",", names=True)
    late = rows["time"] >= start_time
    height = batch_mean(rows["bed_height"][late])
    profiles = []
    for path in sorted((run_dir / "snapshots").glob("snapshot_*.h5")):
        with h5py.File(path, "r") as f:
            if float(f.attrs["time"]) < start_time:
                continue
            eps = f["fields/volume_fraction"][...]
            profiles.append(eps.mean(axis=(1, 2)))  # lateral mean at each height
    profiles = np.array(profiles)
    usable = len(profiles) // BATCHES * BATCHES
    batches = profiles[:usable].reshape(BATCHES, -1, profiles.shape[1]).mean(axis=1)
    return {"bed_height": height, "gas_steps": int(late.sum()), "snapshots": len(profiles),
            "profile_mean": profiles.mean(axis=0).tolist(),
            "profile_error": (batches.std(axis=0, ddof=1) / np.sqrt(BATCHES)).tolist()}


def main() -> None:
    args = [a for a in sys.argv[1:]]
    settings = []
    while "--set" in args:
        i = args.index("--set")
        settings += ["--set", args[i + 1]]
        del args[i:i + 2]
    out = Path(args[0])
    case = args[1] if len(args) > 1 else "demo-2d"
    end_time = float(args[2]) if len(args) > 2 else 2.0
    start_time = float(args[3]) if len(args) > 3 else 0.4
    results = {}
    for ranks in (1, 2):
        run_dir = out / f"{ranks}-rank"
        run(run_dir, ranks, case, end_time, settings)
        results[ranks] = statistics(run_dir, start_time)
    (h1, e1), (h2, e2) = results[1]["bed_height"], results[2]["bed_height"]
    m1, m2 = np.array(results[1]["profile_mean"]), np.array(results[2]["profile_mean"])
    s = np.hypot(np.array(results[1]["profile_error"]), np.array(results[2]["profile_error"]))
    z = np.abs(m1 - m2) / np.where(s > 0, s, np.inf)
    summary = {"case": case, "end_time": end_time, "start_time": start_time, "settings": settings,
               "bed_height_1": [h1, e1], "bed_height_2": [h2, e2],
               "bed_height_difference_in_errors": abs(h1 - h2) / np.hypot(e1, e2),
               "profile_cells_beyond_2_errors": int((z > 2).sum()), "profile_cells_beyond_3_errors": int((z > 3).sum()),
               "profile_cells": len(z), "runs": {str(k): v for k, v in results.items()}}
    out.mkdir(parents=True, exist_ok=True)
    (out / "ranks_statistics.json").write_text(json.dumps(summary, indent=1))
    print(f"bed height: 1 process {1e3 * h1:.3f} ± {1e3 * e1:.3f} mm, 2 ranks {1e3 * h2:.3f} ± {1e3 * e2:.3f} mm "
          f"({summary['bed_height_difference_in_errors']:.2f} combined errors apart)")
    print(f"gas-fraction profile: {summary['profile_cells_beyond_2_errors']} of {len(z)} heights differ by more "
          f"than 2 combined errors, {summary['profile_cells_beyond_3_errors']} by more than 3")


if __name__ == "__main__":
    main()
