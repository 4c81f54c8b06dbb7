"""The paper's figures from one run, correlations on the same axes (matplotlib, Agg backend).

Every function takes the ``RunAnalysis`` and the output folder and returns
(file name or None, note): None with a note saying why when the run cannot give the figure.
Heights are scaled by H0 and velocities by U_in or U_mf as in the paper.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy import stats  # noqa: E402

from ..analysis.correlations import bubble_rise_velocity, darton_bubble_diameter  # noqa: E402
from ..analysis.residence_time import conditional_mean, residence_time_pdf  # noqa: E402
from .run_data import default_catchment_area  # noqa: E402
from .summary import residence_time_sample  # noqa: E402


def _save(fig, out_dir: Path, name: str) -> str:
    fig.tight_layout()
    fig.savefig(Path(out_dir) / name, dpi=110)
    plt.close(fig)
    return name


def _plot_pdf(ax, values, bins, value_range=None, **style):
    """A histogram density drawn as a line with markers; returns the bin edges."""
    density, edges = np.histogram(values, bins=bins, range=value_range, density=True)
    ax.plot(0.5 * (edges[1:] + edges[:-1]), density, "ks-", ms=3, lw=0.8, **style)
    ax.set_ylabel("PDF")
    return edges


def _no_data(ax, text):
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, fontsize=8,
            color="0.4")


def fig8_profiles(run, out_dir):
    """Fig. 8: 12 profiles versus x / H0 (gas from cells, particles from height bins)."""
    gas, part = run.gas_profiles, run.particle_profiles
    if gas is None and part is None:
        return None, "no profiles: no snapshots and no hook output"
    h0, u_in = run.params.initial_bed_height, run.params.inlet_velocity
    fig, axes = plt.subplots(3, 4, figsize=(13, 8.5))
    ax = axes.ravel()
    xg = None if gas is None else np.asarray(gas["height"]) / h0
    xp = None if part is None else np.asarray(part["height"]) / h0
    panels = [
        ("(a) mean $\\varepsilon_f$", "gas", lambda g: [(g["volume_fraction_mean"], "-", None)]),
        ("(b) mean $u_{g,x}/U_{in}$", "gas", lambda g: [
            (np.asarray(g["gas_velocity_mean"])[:, 0] / u_in, "-", "$u_g$"),
            (np.asarray(g["superficial_velocity_mean"])[:, 0] / u_in, "--", "$\\varepsilon_f u_g$")]),
        ("(c) mean $u_{p,x}/U_{in}$", "part", lambda p: [(np.asarray(p["particle_velocity_mean"])[:, 0] / u_in, "-", None)]),
        ("(d) rms $\\varepsilon_f$", "gas", lambda g: [(g["volume_fraction_rms"], "-", None)]),
        ("(e) rms $u_{g,x}/U_{in}$", "gas", lambda g: [(np.asarray(g["gas_velocity_rms"])[:, 0] / u_in, "-", None)]),
        ("(f) rms $u_{g,y}/U_{in}$", "gas", lambda g: [(np.asarray(g["gas_velocity_rms"])[:, k] / u_in, ls, lab)
                                                       for k, ls, lab in ((1, "-", "y"), (2, ":", "z"))
                                                       if run.dimension == 3 or k == 1]),
        ("(g) $\\langle\\varepsilon_f' u_g'\\rangle/U_{in}$", "gas", lambda g: [(np.asarray(g["volume_fraction_gas_velocity_correlation"])[:, 0] / u_in, "-", None)]),
        ("(h) $\\langle\\varepsilon_f' u_p'\\rangle/U_{in}$", "part", lambda p: [(np.asarray(p["volume_fraction_particle_velocity_correlation"])[:, 0] / u_in, "-", None)]),
        ("(i) rms $u_{p,x}/U_{in}$", "part", lambda p: [(np.asarray(p["particle_velocity_rms"])[:, 0] / u_in, "-", None)]),
        ("(j) rms $u_{p,y}/U_{in}$", "part", lambda p: [(np.asarray(p["particle_velocity_rms"])[:, k] / u_in, ls, lab)
                                                        for k, ls, lab in ((1, "-", "y"), (2, ":", "z"))
                                                        if run.dimension == 3 or k == 1]),
        ("(k) $u_{g,x}/U_{in}$ | low $\\varepsilon_f$", "gas", lambda g: [(np.asarray(g["gas_axial_velocity_low"]) / u_in, "-", None)]),
        ("(l) $u_{g,x}/U_{in}$ | high $\\varepsilon_f$", "gas", lambda g: [(np.asarray(g["gas_axial_velocity_high"]) / u_in, "-", None)]),
    ]
    for a, (title, source, curves) in zip(ax, panels):
        a.set_title(title, fontsize=9)
        a.set_xlabel("$x/H_0$", fontsize=8)
        a.tick_params(labelsize=7)
        data, x = (gas, xg) if source == "gas" else (part, xp)
        if data is None:
            _no_data(a, "no gas fields")
            continue
        labelled = False
        for y, ls, lab in curves(data):
            a.plot(x, y, ls, color="k", lw=1, label=lab)
            labelled |= lab is not None
        if title.startswith("(b)"):
            a.axhline(1.0, color="0.6", lw=0.8)
        if labelled:
            a.legend(fontsize=7)
    return _save(fig, out_dir, "fig08_profiles.png"), ""


def fig9_bed_height(run, out_dir, summary):
    if not run.bed_height.times:
        return None, "no particle data"
    p = run.params
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.6))
    s = summary["bed_height"]
    ratio = p.inlet_velocity / p.minimum_fluidization_velocity
    a1.errorbar([ratio], [s["mean"] / p.initial_bed_height],
                yerr=[[max(s["mean"] - s["min"], 0.0) / p.initial_bed_height],
                      [max(s["max"] - s["mean"], 0.0) / p.initial_bed_height]],
                fmt="o" if run.dimension == 2 else "s", mfc="k" if run.dimension == 2 else "w",
                color="k", capsize=4)
    a1.set_xlabel("$U_{in}/U_{mf}$")
    a1.set_ylabel("bed height $/H_0$")
    a1.set_xlim(0, max(10, ratio + 1))
    a1.set_title("Fig. 9: bed height (bars: min, max)", fontsize=9)
    a2.plot(run.bed_height.times, np.asarray(run.bed_height.heights) / p.initial_bed_height, "k-")
    a2.axvline(run.start_time, color="0.6", ls=":")
    a2.set_xlabel("t [s]")
    a2.set_ylabel("bed height $/H_0$")
    a2.set_title("time series (dotted: start of statistics)", fontsize=9)
    return _save(fig, out_dir, "fig09_bed_height.png"), ""


def fig11_residence_time_pdf(run, out_dir, summary):
    rt = residence_time_sample(run, summary)
    if rt is None:
        return None, "no tracers (needs gas fields)"
    if max(len(rt["bed"]), len(rt["top"])) < 2:
        return None, "fewer than two tracers reached the bed height"
    fig, ax = plt.subplots(figsize=(5.5, 4))
    for key, style, label in (("bed", "ks-", "inside the bed ($x = H$)"),
                              ("top", "ko--", "to the top ($x = L_x$)")):
        t = rt[key]
        if len(t) < 2:
            continue
        c, pdf = residence_time_pdf(t, rt["bulk_time"], bins=30)
        ax.plot(c, pdf, style, mfc="k" if key == "bed" else "w", ms=4, lw=0.8, label=label)
    ax.axvline(1.0, color="0.6", lw=0.8)
    ax.set_xlabel("$t_{res}/t_{bulk}$")
    ax.set_ylabel("PDF")
    ax.legend(fontsize=8)
    ax.set_title("Figs. 11-12: residence time, $t_{bulk} = H/U_{in}$", fontsize=9)
    return _save(fig, out_dir, "fig11_residence_time_pdf.png"), ""


def fig13_residence_time_vs_eps(run, out_dir, summary):
    rt = residence_time_sample(run, summary)
    if rt is None or len(rt["bed"]) < 2:
        return None, "no tracers reached the bed height"
    eps_bulk = summary["bed_volume_fraction"]
    c, mean, count = conditional_mean(rt["path_eps"] / eps_bulk, rt["bed"] / rt["bulk_time"], bins=15)
    fig, ax = plt.subplots(figsize=(5.5, 4))
    ok = count >= 5
    ax.plot(c[ok], mean[ok], "k.-")
    ax.set_xlabel("$\\langle\\varepsilon\\rangle_t / \\varepsilon_{bulk}$")
    ax.set_ylabel("$\\{t_{res}\\}/t_{bulk}$")
    ax.set_title("Fig. 13: residence time conditioned on $\\langle\\varepsilon\\rangle_t$ (Eq. 23)", fontsize=9)
    return _save(fig, out_dir, "fig13_residence_time_vs_eps.png"), ""


def _bubble_check(run):
    if run.bubbles is None:
        return "no bubble data (needs gas fields)"
    if len(run.bubbles["equivalent_diameter"]) == 0:
        return "no bubbles were found"
    return ""


def fig16_bubble_number_diameter(run, out_dir, summary):
    why = _bubble_check(run)
    if why:
        return None, why
    p, b = run.params, summary["bubbles"]
    ratio = p.inlet_velocity / p.minimum_fluidization_velocity
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.6))
    a1.plot([ratio], [b["mean_count"]], "ko")
    a1.set_ylabel("bubbles present at once")
    a2.errorbar([ratio], [b["mean_diameter"] / p.initial_bed_height],
                yerr=[b["std_diameter"] / p.initial_bed_height], fmt="ko", capsize=4)
    a2.set_ylabel("$D_e / H_0$ (bars: $\\pm$ 1 std)")
    for a in (a1, a2):
        a.set_xlabel("$U_{in}/U_{mf}$")
        a.set_xlim(0, max(10, ratio + 1))
    fig.suptitle("Fig. 16: instantaneous bubble number and equivalent diameter", fontsize=9)
    return _save(fig, out_dir, "fig16_bubble_number_diameter.png"), ""


def fig17_diameter_pdf(run, out_dir, summary):
    why = _bubble_check(run)
    if why:
        return None, why
    d = np.asarray(run.bubbles["equivalent_diameter"]) / run.params.initial_bed_height
    fig, ax = plt.subplots(figsize=(5.5, 4))
    edges = _plot_pdf(ax, d, bins=min(30, max(5, len(d) // 5)), label="bubbles")
    if len(d) >= 5 and np.ptp(d) > 0:
        shape, loc, scale = stats.lognorm.fit(d, floc=0.0)
        x = np.linspace(edges[0], edges[-1], 200)
        ax.plot(x, stats.lognorm.pdf(x, shape, loc, scale), "k--", lw=1,
                label=f"log-normal fit ($\\sigma$ = {shape:.2f})")
    ax.set_xlabel("$D_e / H_0$")
    ax.legend(fontsize=8)
    ax.set_title("Fig. 17: bubble size distribution", fontsize=9)
    return _save(fig, out_dir, "fig17_diameter_pdf.png"), ""


def fig18_aspect_ratio(run, out_dir, summary):
    why = _bubble_check(run)
    if why:
        return None, why
    ar = np.asarray(run.bubbles["aspect_ratio"])
    ar = ar[np.isfinite(ar)]
    fig, ax = plt.subplots(figsize=(5.5, 4))
    _plot_pdf(ax, ar, bins=20, value_range=(0, max(3.0, ar.max() if ar.size else 3.0)))
    ax.axvline(1.0, color="0.6", lw=0.8)
    ax.set_xlabel("aspect ratio (max horizontal / max vertical extension)")
    ax.set_title("Fig. 18: bubble aspect ratio", fontsize=9)
    return _save(fig, out_dir, "fig18_aspect_ratio.png"), ""


def fig19_eccentricity(run, out_dir, summary):
    if run.dimension != 3:
        return None, "eccentricities are a 3-D analysis (Fig. 19)"
    why = _bubble_check(run)
    if why:
        return None, why
    fig, ax = plt.subplots(figsize=(4.5, 4.5))
    ax.plot(run.bubbles["eccentricity_meridional"], run.bubbles["eccentricity_equatorial"], "k.", ms=3)
    ax.plot([0, 1], [0, 1], color="0.6", lw=0.8)
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.set_xlabel("meridional eccentricity (Eq. 31)")
    ax.set_ylabel("equatorial eccentricity (Eq. 32)")
    ax.set_title("Fig. 19: bubble eccentricities", fontsize=9)
    return _save(fig, out_dir, "fig19_eccentricity.png"), ""


def fig20_rise_velocity(run, out_dir, summary):
    rv = summary["rise"]
    if rv is None or len(rv["rise_velocity"]) == 0:
        return None, "no bubble tracks of three or more positions"
    fig, ax = plt.subplots(figsize=(5.5, 4))
    d = rv["equivalent_diameter"]
    ax.plot(d, rv["rise_velocity"], "k.", ms=3, label="tracked bubbles (central differences)")
    x = np.linspace(0, d.max() * 1.1, 100)
    ax.plot(x, bubble_rise_velocity(x, run.params.gravity), "k--", label="Eq. 33: $0.71\\sqrt{g D_e}$")
    ax.set_xlabel("$D_e$ [m]")
    ax.set_ylabel("$U_B$ [m/s]")
    ax.legend(fontsize=8)
    ax.set_title("Fig. 20: bubble rise velocity", fontsize=9)
    return _save(fig, out_dir, "fig20_rise_velocity.png"), ""


def fig21_diameter_vs_height(run, out_dir, summary):
    why = _bubble_check(run)
    if why:
        return None, why
    p = run.params
    h = np.asarray(run.bubbles["centre"])[:, 0] - (0 if run.grid is None else run.grid.lo[0])
    d = np.asarray(run.bubbles["equivalent_diameter"])
    top = summary["bed_height"]["max"] if np.isfinite(summary["bed_height"]["max"]) else h.max()
    c, mean, count = conditional_mean(h, d, bins=15, value_range=(0.0, max(top, h.max())))
    fig, ax = plt.subplots(figsize=(5.5, 4))
    ok = count > 0
    ax.plot(c[ok] / p.initial_bed_height, mean[ok] / p.initial_bed_height, "ko-", ms=3,
            label="number-averaged $D_e$")
    x = np.linspace(0, max(top, h.max()), 100)
    a0 = default_catchment_area(p, run.grid)
    ax.plot(x / p.initial_bed_height,
            darton_bubble_diameter(x, p.inlet_velocity, p.minimum_fluidization_velocity, a0,
                                   p.gravity) / p.initial_bed_height,
            "k--", label=f"Darton, Eq. 34 ($4\\sqrt{{A_0}}$ = {4 * np.sqrt(a0):.3g} m)")
    ax.set_xlabel("$x / H_0$ (bubble centre)")
    ax.set_ylabel("$D_e / H_0$")
    ax.legend(fontsize=8)
    ax.set_title("Fig. 21: bubble diameter versus height", fontsize=9)
    return _save(fig, out_dir, "fig21_diameter_vs_height.png"), ""


FIGURES = [
    ("Fig. 8", "Cross-section and time-averaged profiles", fig8_profiles, False),
    ("Fig. 9", "Bed height (99 % of the particles below)", fig9_bed_height, True),
    ("Figs. 11-12", "PDF of normalised residence times", fig11_residence_time_pdf, True),
    ("Fig. 13", "Residence time conditioned on the path-averaged volume fraction",
     fig13_residence_time_vs_eps, True),
    ("Fig. 16", "Bubble number and equivalent diameter", fig16_bubble_number_diameter, True),
    ("Fig. 17", "PDF of bubble equivalent diameter", fig17_diameter_pdf, True),
    ("Fig. 18", "PDF of bubble aspect ratio", fig18_aspect_ratio, True),
    ("Fig. 19", "Bubble eccentricities (3-D)", fig19_eccentricity, True),
    ("Fig. 20", "Bubble rise velocity against Eq. 33", fig20_rise_velocity, True),
    ("Fig. 21", "Mean bubble diameter versus height against Darton (Eq. 34)",
     fig21_diameter_vs_height, True),
]


def draw_all(run, out_dir, summary) -> list[tuple[str, str, str | None, str]]:
    """(label, caption, file or None, note) for every figure; a failure becomes a note."""
    out = []
    for label, caption, draw, wants_summary in FIGURES:
        try:
            name, note = draw(run, out_dir, summary) if wants_summary else draw(run, out_dir)
        except Exception as exc:  # a figure that cannot be drawn must not stop the report
            plt.close("all")
            name, note = None, f"could not be drawn: {type(exc).__name__}: {exc}"
        out.append((label, caption, name, note))
    return out

