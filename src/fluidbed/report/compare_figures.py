"""The figures of ``report --compare``: every run on one axis, 2-D runs as filled circles and
3-D runs as open squares, as the paper draws them. Each function takes the list of (run,
summary, headline row) and the output folder and returns the file name, or None when no run
has the data."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .figures import _save, plt


def _marker(row) -> dict:
    return {"fmt": "o", "mfc": "k", "color": "k"} if row["dimension"] == 2 else {"fmt": "s", "mfc": "w", "color": "k"}


def fig9_bed_height(runs, out_dir: Path) -> str | None:
    fig, ax = plt.subplots(figsize=(5.5, 4))
    for _, _, row in runs:
        h = row["bed_height_over_h0"]
        ax.errorbar([row["inlet_factor"]], [h], yerr=[[h - row["bed_height_min_over_h0"]],
                                                      [row["bed_height_max_over_h0"] - h]],
                    capsize=4, elinewidth=0.8, **_marker(row))
        if row["bed_height_over_h0_error"] == row["bed_height_over_h0_error"]:
            ax.errorbar([row["inlet_factor"]], [h], yerr=[row["bed_height_over_h0_error"]], capsize=0,
                        elinewidth=3, fmt="none", color="0.4")
    ax.set_xlabel("$U_{in}/U_{mf}$")
    ax.set_ylabel("bed height $/H_0$")
    ax.set_xlim(0, 10)
    ax.set_title("Fig. 9: bed height (thin bars: min, max; thick: ± error of the mean)", fontsize=8)
    return _save(fig, out_dir, "compare_fig09_bed_height.png")


def fig16_bubbles(runs, out_dir: Path) -> str | None:
    rows = [row for _, summary, row in runs if summary["bubbles"] is not None]
    if not rows:
        return None
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.6))
    for row in rows:
        a1.errorbar([row["inlet_factor"]], [row["bubbles_at_once"]], yerr=[_finite(row["bubbles_at_once_error"])],
                    capsize=4, **_marker(row))
        a2.errorbar([row["inlet_factor"]], [row["bubble_diameter_over_h0"]],
                    yerr=[_finite(row["bubble_diameter_spread_over_h0"])], capsize=4, **_marker(row))
    a1.set_ylabel("bubbles present at once (± error)")
    a2.set_ylabel("$D_e / H_0$ (bars: ± 1 std)")
    for a in (a1, a2):
        a.set_xlabel("$U_{in}/U_{mf}$")
        a.set_xlim(0, 10)
    fig.suptitle("Fig. 16: bubble number and equivalent diameter", fontsize=9)
    return _save(fig, out_dir, "compare_fig16_bubbles.png")


def fig5_profiles(runs, out_dir: Path) -> str | None:
    with_gas = [(run, row) for run, _, row in runs if run.gas_profiles is not None]
    if not with_gas:
        return None
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 4))
    for run, row in with_gas:
        g = run.gas_profiles
        x = np.asarray(g["height"]) / run.params.initial_bed_height
        label = f"{row['case']} ({row['inlet_factor']:.3g} $U_{{mf}}$, {row['dimension']}-D)"
        a1.plot(np.asarray(g["volume_fraction_mean"]), x, label=label, lw=1)
        a2.plot(np.asarray(g["volume_fraction_rms"]), x, lw=1)
    a1.set_xlabel("mean $\\varepsilon_f$")
    a2.set_xlabel("rms $\\varepsilon_f$")
    for a in (a1, a2):
        a.set_ylabel("$x / H_0$")
    a1.legend(fontsize=7)
    fig.suptitle("Figs. 5, 6: gas volume fraction profiles", fontsize=9)
    return _save(fig, out_dir, "compare_fig05_profiles.png")


def _diameters_after_start(run) -> np.ndarray:
    """D_e / H0 of the bubbles found from the statistics' start on."""
    t = np.asarray(run.bubbles["time"])
    return np.asarray(run.bubbles["equivalent_diameter"])[t >= run.start_time] / run.params.initial_bed_height


def fig17_diameters(runs, out_dir: Path) -> str | None:
    with_bubbles = [(run, row, _diameters_after_start(run)) for run, summary, row in runs
                    if run.bubbles is not None]
    with_bubbles = [(run, row, d) for run, row, d in with_bubbles if len(d) >= 5]
    if not with_bubbles:
        return None
    fig, ax = plt.subplots(figsize=(5.5, 4))
    for run, row, d in with_bubbles:
        density, edges = np.histogram(d, bins=min(30, max(5, len(d) // 5)), density=True)
        ax.plot(0.5 * (edges[1:] + edges[:-1]), density, "-", lw=1,
                label=f"{row['case']} ({row['inlet_factor']:.3g} $U_{{mf}}$)")
    ax.set_xlabel("$D_e / H_0$")
    ax.set_ylabel("PDF")
    ax.legend(fontsize=7)
    ax.set_title("Fig. 17: bubble size distributions", fontsize=9)
    return _save(fig, out_dir, "compare_fig17_diameters.png")


def draw_comparison(runs, out_dir: Path) -> list[tuple[str, str, str]]:
    out = []
    for label, caption, draw in (
            ("Fig. 9", "bed height against the inlet velocity", fig9_bed_height),
            ("Fig. 16", "bubbles present at once and their equivalent diameter", fig16_bubbles),
            ("Figs. 5, 6", "mean and rms gas volume fraction against height", fig5_profiles),
            ("Fig. 17", "distributions of the bubbles' equivalent diameter", fig17_diameters)):
        name = draw(runs, out_dir)
        if name is not None:
            out.append((label, caption, name))
    return out


def _finite(value: float) -> float:
    return value if value == value else 0.0
