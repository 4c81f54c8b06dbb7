"""How friction moves a bed: two runs of one case, without and with friction, side by side over
their own statistics windows (validation/README.md, "R3 with friction from the developed bed"):

    python validation/friction_effect.py FRICTIONLESS_DIR FRICTIONAL_DIR [--min-cells 3]

Each directory is a run's (validation/runs/NAME) or its kept statistics (validation/results/NAME),
read from its case's analysis.start_time. Prints a Markdown table: the statistics' window, the
bed height H/H0 with its batch-means error and its min-max range, 1 - eps_bulk, the median
bubble aspect ratio (largest horizontal over largest vertical extent, Busciglio's: above 1 flat,
below 1 tall) of every void the identification finds (Eq. 24, eps_f > 0.85) and of those at
least --min-cells cells across (D_e >= min_cells dx), and the mean D_e / H0 of both.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from fluidbed.report.compute import analyse_run, resolved_bubbles
from fluidbed.report.paper import measured, statistics_start


def row(run_dir: Path, min_cells: float) -> dict:
    """One run's line: the run analysed once, its bubble measures of every void and of those at
    least min_cells cells across (the vertical spacing)."""
    start = statistics_start(run_dir)
    run = analyse_run(run_dir, start_time=start)
    name = Path(run_dir).name
    every = measured(name, run)
    resolved = measured(name, resolved_bubbles(run, min_cells * float(run.grid.spacing[0])))
    height, error = every.height
    b, r = every.bubbles or {}, resolved.bubbles or {}
    return {"run": name, "friction": run.params.friction, "window": (start, start + every.convergence["duration"]),
            "height": height, "error": error, "range": every.height_range, "packing": every.packing[0],
            "aspect_all": b.get("aspect_median", float("nan")), "aspect_resolved": r.get("aspect_median", float("nan")),
            "mean_all": b.get("mean", float("nan")), "mean_resolved": r.get("mean", float("nan"))}


def table(rows: list[dict], min_cells: float) -> str:
    head = ("| run | friction | statistics from - to [s] | H / H0 | min-max range / H0 | 1 - eps_bulk "
            f"| median aspect ratio, all voids | the same, D_e >= {min_cells:g} dx | mean D_e / H0, all "
            f"| the same, D_e >= {min_cells:g} dx |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in rows:
        lines.append(f"| {r['run']} | {r['friction']:g} | {r['window'][0]:.3f} - {r['window'][1]:.3f} "
                     f"| {r['height']:.3f} ± {r['error']:.3f} | {r['range']:.3f} | {r['packing']:.3f} "
                     f"| {r['aspect_all']:.3f} | {r['aspect_resolved']:.3f} | {r['mean_all']:.4f} "
                     f"| {r['mean_resolved']:.4f} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", type=Path)
    parser.add_argument("--min-cells", type=float, default=3.0)
    args = parser.parse_args(argv)
    print(table([row(r, args.min_cells) for r in args.runs], args.min_cells), end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
