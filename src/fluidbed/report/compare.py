"""Several runs side by side, as the paper draws its studies (``fluidbed report --compare RUN_DIR
...``): Fig. 9 (bed height against U_in/U_mf, R1-R5 and the 3-D bed on one axis), Fig. 16
(bubbles present at once and their D_e), the mean and rms eps_f profiles of Figs. 5 and 6, the
D_e distributions of Fig. 17, and a table of headline numbers per run with batch-means errors,
written as ``comparison.csv`` (one row per run, for docs/validation.md and tests) and an HTML
page.

``compare_runs(run_dirs, out_dir, start_time=0.0) -> Path`` (the page's path).
"""

from __future__ import annotations

import csv
import html
import io
from pathlib import Path

from .compute import analyse_run, resolved_bubbles
from .summary import summarise

#: The table's columns: key, heading.
COLUMNS = (
    ("run", "run directory"), ("case", "case"), ("dimension", "D"),
    ("inlet_factor", "U_in/U_mf"),
    ("bed_height_over_h0", "H/H0"), ("bed_height_over_h0_error", "± (batch means)"),
    ("bed_height_min_over_h0", "min H/H0"), ("bed_height_max_over_h0", "max H/H0"),
    ("bed_volume_fraction", "eps_bulk"), ("bed_volume_fraction_error", "±"), ("packing", "1 - eps_bulk"),
    ("bubbles_at_once", "bubbles at once"), ("bubbles_at_once_error", "±"),
    ("bubble_diameter_over_h0", "D_e/H0"), ("bubble_diameter_over_h0_error", "±"),
    ("bubble_diameter_spread_over_h0", "std D_e/H0"),
    ("residence_mean", "t_res/t_bulk"), ("residence_p10", "10 %"), ("residence_p90", "90 %"),
    ("bed_height_samples", "H samples"), ("statistics_from", "from t [s]"),
)


def headline(run_dir: Path, run, summary) -> dict:
    """One run's row of the table (heights and sizes over H0, as the paper gives them)."""
    p = run.params
    h0 = p.initial_bed_height
    bed, bubbles, residence = summary["bed_height"], summary["bubbles"] or {}, summary["residence"] or {}
    nan = float("nan")
    eps = summary["bed_volume_fraction"]
    return {
        "run": run_dir.name, "case": p.name, "dimension": run.dimension,
        "inlet_factor": p.inlet_velocity / p.minimum_fluidization_velocity,
        "bed_height_over_h0": bed["mean"] / h0, "bed_height_over_h0_error": bed["error"] / h0,
        "bed_height_min_over_h0": bed["min"] / h0, "bed_height_max_over_h0": bed["max"] / h0,
        "bed_volume_fraction": eps, "bed_volume_fraction_error": summary["bed_volume_fraction_error"],
        "packing": 1.0 - eps,
        "bubbles_at_once": bubbles.get("mean_count", nan), "bubbles_at_once_error": bubbles.get("count_error", nan),
        "bubble_diameter_over_h0": bubbles.get("mean_diameter", nan) / h0,
        "bubble_diameter_over_h0_error": bubbles.get("diameter_error", nan) / h0,
        "bubble_diameter_spread_over_h0": bubbles.get("std_diameter", nan) / h0,
        "residence_mean": residence.get("mean", nan), "residence_p10": residence.get("p10", nan),
        "residence_p90": residence.get("p90", nan),
        "bed_height_samples": bed["samples"], "statistics_from": run.start_time,
    }


def compare_runs(run_dirs, out_dir, start_time: float = 0.0, min_bubble_diameter: float = 0.0) -> Path:
    run_dirs = [Path(d) for d in run_dirs]
    for d in run_dirs:
        if not d.is_dir():
            raise FileNotFoundError(f"report --compare: run directory {d} does not exist")
    if len({d.resolve() for d in run_dirs}) != len(run_dirs):
        raise ValueError("report --compare: a run directory is given twice")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    runs = []
    for d in run_dirs:
        run = resolved_bubbles(analyse_run(d, start_time=start_time), min_bubble_diameter)
        summary = summarise(run)
        runs.append((run, summary, headline(d, run, summary)))
    runs.sort(key=lambda r: (r[2]["dimension"], r[2]["inlet_factor"]))
    rows = [r[2] for r in runs]
    _write_atomic(out_dir / "comparison.csv", _csv(rows))
    from .compare_figures import draw_comparison

    figures = draw_comparison(runs, out_dir)
    page = out_dir / "index.html"
    _write_atomic(page, _page(rows, figures))
    return page


def read_comparison(path) -> list[dict]:
    """comparison.csv back as rows of numbers (text for the run and case names)."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return [{k: (v if k in ("run", "case") else float(v)) for k, v in row.items()} for row in rows]


def _csv(rows) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=[k for k, _ in COLUMNS], lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()})
    return buffer.getvalue()


def _page(rows, figures) -> str:
    def cell(v):
        return "–" if isinstance(v, float) and v != v else html.escape(f"{v:.4g}" if isinstance(v, float) else str(v))

    parts = ["<!DOCTYPE html>", "<html><head><meta charset='utf-8'><title>fluidbed: runs compared</title>",
             "<style>body{font-family:sans-serif;max-width:1300px;margin:auto}td,th{padding:2px 8px}"
             "figure{margin:1em 0}</style></head><body>", "<h1>fluidbed: runs compared</h1>",
             "<p>Errors (±) are batch-means standard errors of the means (10 batches); min and max are "
             "over the samples after the start of the statistics. Also in <code>comparison.csv</code>.</p>",
             "<table><tr>" + "".join(f"<th>{html.escape(h)}</th>" for _, h in COLUMNS) + "</tr>"]
    for row in rows:
        parts.append("<tr>" + "".join(f"<td>{cell(row[k])}</td>" for k, _ in COLUMNS) + "</tr>")
    parts.append("</table><h2>Figures (numbered as in Pepiot &amp; Desjardins 2012)</h2>")
    for label, caption, name in figures:
        parts.append(f"<figure><img src='{html.escape(name)}' alt='{html.escape(label)}'>"
                     f"<figcaption><b>{html.escape(label)}</b>: {html.escape(caption)}</figcaption></figure>")
    parts.append("</body></html>")
    return "\n".join(parts)


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)
