"""The paper's figures (Section 5) and headline numbers from a run directory, as an HTML page.

``build_report(run_dir, out_dir=None, start_time=0.0, min_bubble_diameter=0.0) -> Path`` writes
``index.html`` and the PNG figures into ``out_dir`` (default ``RUN_DIR/report``) and returns the
page's path; ``compare_runs(run_dirs, out_dir, start_time=0.0, min_bubble_diameter=0.0) -> Path``
draws several runs on common axes with a table of their headline numbers (``compare``);
``main(argv)`` is the command line (``fluidbed report RUN_DIR``, ``fluidbed report --compare
RUN_DIR ...``). min_bubble_diameter [m] leaves the smaller bubbles and tracks out of the bubble
statistics (``compute.resolved_bubbles``; 0: every region of Eq. 24, as the paper counts them).
"""

from __future__ import annotations

import argparse
import html
from pathlib import Path

from .compare import compare_runs
from .compute import analyse_run, resolved_bubbles
from .figures import draw_all
from .summary import summarise


def _fmt(value, unit="", digits=4):
    if value is None:
        return "–"
    try:
        if value != value:  # NaN
            return "–"
    except TypeError:
        return html.escape(str(value))
    return f"{value:.{digits}g}{(' ' + unit) if unit else ''}"


def _table(run, summary) -> list[tuple[str, str]]:
    p = run.params
    bed = summary["bed_height"]
    rows = [
        ("case", html.escape(p.name)),
        ("dimension", str(run.dimension)),
        ("snapshots read", str(len(run.snapshot_times))),
        ("statistics from t", _fmt(run.start_time, "s")),
        ("U_mf (Eq. 22)", _fmt(p.minimum_fluidization_velocity, "m/s")),
        ("U_in", f"{_fmt(p.inlet_velocity, 'm/s')} = {_fmt(p.inlet_velocity / p.minimum_fluidization_velocity, '', 3)} U_mf"),
        ("mean bed height H ± error (min, max)",
         f"{_fmt(bed['mean'], 'm')} ± {_fmt(bed['error'], 'm', 2)} = {_fmt(bed['mean'] / p.initial_bed_height, '', 3)} H0 "
         f"({_fmt(bed['min'], 'm')}, {_fmt(bed['max'], 'm')}); {bed['samples']} samples"),
        ("mean ε_f in the bed (ε_bulk) ± error",
         f"{_fmt(summary['bed_volume_fraction'])} ± {_fmt(summary['bed_volume_fraction_error'], '', 2)}"),
    ]
    b = summary["bubbles"]
    if b is not None:
        rows += [("bubbles present at once (mean ± std; error of the mean)",
                  f"{_fmt(b['mean_count'], '', 3)} ± {_fmt(b['std_count'], '', 3)}; ± {_fmt(b['count_error'], '', 2)}"),
                 ("bubble D_e (mean ± std; error of the mean)",
                  f"{_fmt(b['mean_diameter'], 'm')} ± {_fmt(b['std_diameter'], 'm')}; ± {_fmt(b['diameter_error'], 'm', 2)}"),
                 ("bubbles found / fields searched", f"{b['found']} / {b['searches']}")]
    else:
        rows.append(("bubbles", "no gas fields"))
    r = summary["residence"]
    if r is not None:
        rows += [("t_bulk = H / U_in", _fmt(r["bulk_time"], "s")),
                 ("t_res / t_bulk in the bed: mean ± std", f"{_fmt(r['mean'], '', 3)} ± {_fmt(r['std'], '', 3)}"),
                 ("t_res / t_bulk: 10 % – 90 %", f"{_fmt(r['p10'], '', 3)} – {_fmt(r['p90'], '', 3)} ({r['tracers']} tracers)")]
    else:
        rows.append(("residence time", "no tracers"))
    return rows


def build_report(run_dir, out_dir=None, start_time: float = 0.0, min_bubble_diameter: float = 0.0) -> Path:
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise FileNotFoundError(f"report: run directory {run_dir} does not exist")
    out_dir = Path(out_dir) if out_dir is not None else run_dir / "report"
    out_dir.mkdir(parents=True, exist_ok=True)
    run = resolved_bubbles(analyse_run(run_dir, start_time=start_time), min_bubble_diameter)
    summary = summarise(run)
    figures = draw_all(run, out_dir, summary)
    parts = ["<!DOCTYPE html>", "<html><head><meta charset='utf-8'>",
             f"<title>fluidbed report: {html.escape(run.params.name)}</title>",
             "<style>body{font-family:sans-serif;max-width:1100px;margin:auto}"
             "td,th{padding:2px 10px;text-align:left}figure{margin:1em 0}"
             ".note{color:#666}</style></head><body>",
             f"<h1>fluidbed report: {html.escape(run.params.name)}</h1>",
             f"<p>Run directory: <code>{html.escape(str(run_dir))}</code></p>",
             "<h2>Headline numbers</h2>",
             "<p class='note'>Errors of the means are batch-means standard errors (10 batches).</p><table>"]
    parts += [f"<tr><th>{html.escape(k)}</th><td>{v}</td></tr>" for k, v in _table(run, summary)]
    parts.append("</table>")
    if run.notes:
        parts.append("<h2>Sources</h2><ul>" + "".join(f"<li>{html.escape(n)}</li>" for n in run.notes) + "</ul>")
    parts.append("<h2>Figures (numbered as in Pepiot &amp; Desjardins 2012)</h2>")
    for label, caption, name, note in figures:
        if name is None:
            parts.append(f"<p class='note'><b>{html.escape(label)}</b> ({html.escape(caption)}): "
                         f"skipped — {html.escape(note)}.</p>")
        else:
            parts.append(f"<figure><img src='{html.escape(name)}' alt='{html.escape(label)}'>"
                         f"<figcaption><b>{html.escape(label)}</b>: {html.escape(caption)}</figcaption></figure>")
    parts.append("</body></html>")
    page = out_dir / "index.html"
    tmp = page.with_suffix(".html.tmp")
    tmp.write_text("\n".join(parts), encoding="utf-8")
    tmp.replace(page)
    return page


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="fluidbed report",
                                     description="The paper's figures and headline numbers from a run directory, "
                                                 "or from several side by side (--compare).")
    parser.add_argument("run_dir", nargs="+", help="run directory (snapshots/, analysis/, case.toml); "
                        "several with --compare")
    parser.add_argument("--compare", action="store_true",
                        help="draw the runs on common axes (Figs. 5, 9, 16, 17) and tabulate their headline "
                             "numbers with batch-means errors (comparison.csv)")
    parser.add_argument("-o", "--output", default=None,
                        help="output folder (default RUN_DIR/report; with --compare: ./comparison)")
    parser.add_argument("--start-time", type=float, default=0.0,
                        help="simulated time [s] from which statistics are accumulated (default 0)")
    parser.add_argument("--min-bubble-diameter", type=float, default=0.0, metavar="D",
                        help="leave bubbles (and tracks, by their median) of equivalent diameter below D [m] out "
                             "of the bubble statistics (default 0: every region of eps_f above the cut-off)")
    args = parser.parse_args(argv)
    if not args.min_bubble_diameter >= 0.0:
        parser.error(f"--min-bubble-diameter: {args.min_bubble_diameter} m; must be 0 or more")
    if not args.compare and len(args.run_dir) > 1:
        parser.error(f"run_dir: {len(args.run_dir)} given; one, or several with --compare")
    try:
        if args.compare:
            page = compare_runs(args.run_dir, args.output or "comparison", args.start_time,
                                args.min_bubble_diameter)
        else:
            page = build_report(args.run_dir[0], args.output, args.start_time, args.min_bubble_diameter)
    except (FileNotFoundError, ValueError) as exc:
        parser.error(str(exc))
    print(page)
    return 0


__all__ = ["build_report", "compare_runs", "main"]
