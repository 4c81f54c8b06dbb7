"""The paper's Section 5 statements, checked point by point against runs (docs/validation.md).

``paper_table(run_dirs, start_time=None) -> str`` reads each run directory (a run's own, or the
statistics kept of it in validation/results/), finds which of the paper's cases it is
(``paper_metrics.paper_cases``), and returns two Markdown tables: the runs with the convergence
of their statistics, and one row per statement with fluidbed's numbers and a verdict:
- "agrees" / "disagrees": every run the statement needs is there and converged;
- "open": a run is missing or not converged yet; the row still says whether the statement
  holds on the runs at hand ("so far").
``validation/compare.py`` writes them into docs/validation.md, and a test rebuilds them from the
committed statistics.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import paper_metrics as pm
from .compute import analyse_run, resolved_bubbles
from .run_data import read_case
from .summary import summarise

R_CASES = ("R1", "R2", "R3", "R4", "R5")
NAN = float("nan")
P_CASES = ("P1", "P2", "P3", "P4", "P5")


@dataclass
class Entry:
    """One run and the measures the statements read."""

    name: str
    run: object
    summary: dict
    convergence: dict
    bubbles: dict | None
    rise: dict | None
    residence: dict | None
    darton: float

    @property
    def height(self) -> tuple[float, float]:
        """Mean bed height over H0 and its batch-means error."""
        b, h0 = self.summary["bed_height"], self.run.params.initial_bed_height
        return b["mean"] / h0, b["error"] / h0

    @property
    def packing(self) -> tuple[float, float]:
        return 1.0 - self.summary["bed_volume_fraction"], self.summary["bed_volume_fraction_error"]

    @property
    def height_range(self) -> float:
        b = self.summary["bed_height"]
        return (b["max"] - b["min"]) / self.run.params.initial_bed_height


def statistics_start(run_dir) -> float:
    """The run's own analysis.start_time (0 when its case does not say)."""
    return float(read_case(run_dir).get("analysis", {}).get("start_time", 0.0))


def evaluate_run(run_dir, start_time: float | None = None, min_bubble_diameter: float = 0.0) -> Entry:
    """A run's measures, its statistics taken from start_time (default: its case's), of the
    bubbles at least min_bubble_diameter [m] across (0: all, as the paper identifies them)."""
    start = statistics_start(run_dir) if start_time is None else start_time
    run = analyse_run(run_dir, start_time=start)
    return measured(Path(run_dir).name, resolved_bubbles(run, min_bubble_diameter))


def measured(name: str, run) -> Entry:
    """The measures the statements read, of an analysed run."""
    summary = summarise(run)
    return Entry(name=name, run=run, summary=summary,
                 convergence=pm.convergence(run), bubbles=pm.bubble_measures(run),
                 rise=pm.rise_measures(summary["rise"], run.params.gravity),
                 residence=pm.residence_measures(summary),
                 darton=pm.darton_ratio(run, summary["bed_height"]["mean"]))


def by_case(entries: list[Entry]) -> dict[str, Entry]:
    """Each paper case's run; of two runs of one case, the one with the longer statistics."""
    out = {}
    for e in sorted(entries, key=lambda e: e.convergence["duration"]):
        for case in pm.paper_cases(e.run):
            out[case] = e
    return out


def _pm(value: float, error: float, digits: int = 3) -> str:
    if not np.isfinite(value):
        return "–"
    text = f"{value:.{digits}g}"
    return text + (f" ± {error:.2g}" if np.isfinite(error) else "")


def _num(value: float, digits: int = 2) -> str:
    return _pm(value, NAN, digits)


def _verdict(cases: dict, needed, holds: bool | None) -> str:
    """The verdict on a statement that needs the runs ``needed``; holds: on the runs at hand
    (None: nothing to judge yet)."""
    missing = [c for c in needed if c not in cases]
    young = [c for c in needed if c in cases and not cases[c].convergence["converged"]]
    so_far = "" if holds is None else f"; so far it {'holds' if holds else 'fails'}"
    if missing:
        return f"open: needs {', '.join(missing)}{so_far}"
    if young:
        return f"open: {', '.join(young)} not converged{so_far}"
    return "agrees" if holds else "disagrees"


def _listing(cases, names, text) -> str:
    parts = [f"{n} {text(cases[n])}" for n in names if n in cases]
    return "; ".join(parts) if parts else "no statistics yet"


def _increasing(values) -> bool | None:
    values = [v for v in values if np.isfinite(v)]
    return None if len(values) < 2 else bool(np.all(np.diff(values) > 0))


def _profile_distances(profiles: dict, reference: str, bed_height: float) -> dict:
    """Each other width's rms difference of the mean eps_f profile to the reference run's below
    the reference's bed height (over H0), in their combined sampling errors."""
    x0, m0, e0 = profiles[reference]
    inside = x0 <= bed_height
    ratios = {}
    for name, (x, m, e) in profiles.items():
        if name != reference and inside.any():
            d = np.interp(x0[inside], x, m) - m0[inside]
            sigma = np.sqrt(np.interp(x0[inside], x, e) ** 2 + e0[inside] ** 2)
            ratios[name] = float(np.sqrt(np.mean(d ** 2)) / np.sqrt(np.mean(sigma ** 2)))
    return ratios


def statement_widths(cases):
    """1. P1, P2 differ from P5; P3, P4 agree with it (mean eps_f profiles below the bed)."""
    profiles = {n: pm.volume_fraction_profile(cases[n].run) for n in P_CASES if n in cases}
    profiles = {n: p for n, p in profiles.items() if p is not None}
    # Until P5 has run, the narrower widths are set against P4, which the paper finds as P5.
    if "P5" in profiles:
        reference, lead = "P5", "rms difference of mean eps_f to P5 below its bed height, in sampling errors: "
    elif "P4" in profiles and any(n in cases for n in P_CASES[:3]):
        reference, lead = "P4", ("P5 not run yet; rms difference of mean eps_f to P4 (as P5 in the paper) below its "
                                 "bed height, in sampling errors: ")
    else:
        return "needs P5's profiles as the reference", _verdict(cases, P_CASES, None)
    ratios = _profile_distances(profiles, reference, cases[reference].height[0])
    value = lead + (", ".join(f"{n} {_pm(r, NAN, 2)}" for n, r in ratios.items()) or "no other width yet")
    known = {n: r for n, r in ratios.items() if np.isfinite(r)}
    holds = all((r > 3.0) == (n in ("P1", "P2")) for n, r in known.items()) if known else None
    return value, _verdict(cases, P_CASES, holds)


def statement_packing(cases):
    """2. 1 - <eps_f> in the bed falls from near 0.52 (U_mf) to about 0.25 at 9 U_mf."""
    value = _listing(cases, R_CASES, lambda e: _pm(*e.packing))
    packs = [cases[n].packing[0] for n in R_CASES if n in cases]
    falling = _increasing(packs[::-1])
    holds = None
    if "R1" in cases and "R5" in cases and falling is not None:
        holds = bool(falling and abs(cases["R5"].packing[0] - 0.25) <= 0.05
                     and abs(cases["R1"].packing[0] - 0.52) <= 0.07)
    return value, _verdict(cases, R_CASES, holds)


def statement_height(cases):
    """3. The bed height and its min-max range grow with U_in (Fig. 9); the 3-D bed is about
    10 % lower than 2-D R3 and varies less."""
    value = _listing(cases, R_CASES + ("3D",),
                     lambda e: f"H/H0 {_pm(*e.height)}, range {_num(e.height_range)}")
    parts = [_increasing([cases[n].height[0] for n in R_CASES if n in cases]),
             _increasing([cases[n].height_range for n in R_CASES if n in cases])]
    if "3D" in cases and "R3" in cases:
        lower = 1.0 - cases["3D"].height[0] / cases["R3"].height[0]
        value += f"; 3-D {_num(100 * lower)} % lower than R3"
        parts += [0.05 <= lower <= 0.15, cases["3D"].height_range < cases["R3"].height_range]
    known = [p for p in parts if p is not None]
    return value, _verdict(cases, R_CASES + ("3D",), all(known) if known else None)


def statement_quiet(cases):
    """4. Below 4 U_mf the bed is quiet, with small bubbles near the top; bubbles form lower and
    grow larger as U_in rises."""
    have = [n for n in R_CASES if n in cases and cases[n].bubbles]
    value = _listing(cases, have, lambda e: f"tracks start at {_num(e.bubbles['birth_height'])} H, "
                     f"mean D_e/H0 {_num(e.bubbles['mean'])}")
    lower = _increasing([cases[n].bubbles["birth_height"] for n in have][::-1])
    larger = _increasing([cases[n].bubbles["mean"] for n in have])
    holds = None if lower is None or larger is None else bool(lower and larger)
    return value, _verdict(cases, R_CASES, holds)


def statement_bubble_count(cases):
    """5. The number of bubbles at once plateaus beyond 7 U_mf while their mean D_e and spread
    keep growing; the largest at 9 U_mf reach about 3 times those at 3.75 U_mf."""
    have = [n for n in R_CASES if n in cases and cases[n].summary["bubbles"] and cases[n].bubbles]
    value = _listing(cases, have, lambda e: f"{_pm(e.summary['bubbles']['mean_count'], e.summary['bubbles']['count_error'])} "
                     f"at once, D_e/H0 {_num(e.bubbles['mean'])} (std {_num(e.bubbles['std'])}, "
                     f"95 % {_num(e.bubbles['p95'])})")
    holds = None
    if all(n in have for n in ("R1", "R4", "R5")):
        b4, b5 = cases["R4"].summary["bubbles"], cases["R5"].summary["bubbles"]
        plateau = abs(b5["mean_count"] - b4["mean_count"]) <= 2.0 * np.hypot(b4["count_error"], b5["count_error"])
        growing = (cases["R5"].bubbles["mean"] > cases["R4"].bubbles["mean"]
                   and cases["R5"].bubbles["std"] > cases["R4"].bubbles["std"])
        largest = cases["R5"].bubbles["p95"] / cases["R1"].bubbles["p95"]
        value += f"; 95th-percentile D_e of R5 over R1: {_num(largest)}"
        holds = bool(plateau and growing and 2.0 <= largest <= 4.0)
    return value, _verdict(cases, R_CASES, holds)


def statement_lognormal(cases):
    """6. D_e distributions are roughly log-normal (Kolmogorov-Smirnov distance of the fit
    below 0.1), with a variance that grows with U_in."""
    have = [n for n in R_CASES if n in cases and cases[n].bubbles]
    value = _listing(cases, have, lambda e: f"sigma {_num(e.bubbles['lognormal_sigma'])}, "
                     f"KS distance {_num(e.bubbles['lognormal_distance'])}")
    holds = None
    if have:
        fits = all(cases[n].bubbles["lognormal_distance"] < 0.1 for n in have)
        trend = _increasing([cases[n].bubbles["lognormal_sigma"] for n in have])
        holds = bool(fits and trend is not False)
    return value, _verdict(cases, R_CASES, holds)


def statement_aspect(cases):
    """7. Horizontally elongated bubbles at low U_in (aspect ratio above 1), rounder at high U_in."""
    have = [n for n in R_CASES if n in cases and cases[n].bubbles]
    value = _listing(cases, have, lambda e: f"median aspect ratio {_num(e.bubbles['aspect_median'], 3)}")
    holds = None
    if "R1" in have and "R5" in have:
        a1, a5 = cases["R1"].bubbles["aspect_median"], cases["R5"].bubbles["aspect_median"]
        holds = bool(a1 > 1.0 and abs(a5 - 1.0) < abs(a1 - 1.0))
    return value, _verdict(cases, ("R1", "R5"), holds)


def statement_rise(cases):
    """8. 2-D rise velocities lie below U_B = 0.71 sqrt(g D_e) but stay proportional to
    sqrt(D_e); in 3-D they follow Eq. 33 closely (fit coefficient within 20 % of 0.71)."""
    have = [n for n in R_CASES + ("3D",) if n in cases and cases[n].rise]
    value = _listing(cases, have, lambda e: f"U_B = {_pm(e.rise['coefficient'], e.rise['coefficient_error'], 2)} "
                     f"sqrt(g D_e), U_B ~ D_e^{_pm(e.rise['exponent'], e.rise['exponent_error'], 2)}")
    checks = []
    for n in have:
        r = cases[n].rise
        if n == "3D":
            checks.append(abs(r["coefficient"] / 0.71 - 1.0) <= 0.2)
        else:
            checks.append(r["coefficient"] < 0.71 and abs(r["exponent"] - 0.5) <= max(0.1, 2 * r["exponent_error"]))
    return value, _verdict(cases, R_CASES + ("3D",), all(checks) if checks else None)


def statement_darton(cases):
    """9. Mean D_e against height: 2-D below Darton's correlation (Eq. 34) at low U_in, 3-D
    close to it (the mean ratio of D_e to D_b between 0.2 and 0.8 of the bed height)."""
    have = [n for n in R_CASES + ("3D",) if n in cases and np.isfinite(cases[n].darton)]
    value = _listing(cases, have, lambda e: f"D_e / D_b {_num(e.darton)}")
    checks = [(0.8 <= cases[n].darton <= 1.25) if n == "3D" else cases[n].darton < 1.0
              for n in have if n in ("R1", "R2", "R3", "3D")]
    return value, _verdict(cases, ("R1", "R2", "R3", "3D"), all(checks) if checks else None)


def statement_residence(cases):
    """10. Gas residence times spread widely, and tracers that crossed more dilute regions reach
    the bed height sooner (Fig. 13: a negative rank correlation of t_res with <eps>_t)."""
    have = [n for n in R_CASES + ("3D",) if n in cases and cases[n].residence]
    value = _listing(cases, have, lambda e: f"t_res/t_bulk 10-90 % {_num(e.residence['p10'])}-"
                     f"{_num(e.residence['p90'])}, Spearman {_num(e.residence['spearman'])} "
                     f"({e.residence['tracers']} tracers)")
    checks = [cases[n].residence["p90"] > 2.0 * cases[n].residence["p10"]
              and cases[n].residence["spearman"] < 0.0 for n in have]
    return value, _verdict(cases, R_CASES + ("3D",), all(checks) if checks else None)


def statement_eccentricity(cases):
    """11. 3-D bubbles are mostly tubular to prolate (Fig. 19)."""
    share = pm.prolate_share(cases["3D"].run) if "3D" in cases else None
    value = "no 3-D run yet" if share is None else f"{share:.0%} nearer prolate than oblate"
    return value, _verdict(cases, ("3D",), None if share is None else share > 0.5)


STATEMENTS = (statement_widths, statement_packing, statement_height, statement_quiet,
              statement_bubble_count, statement_lognormal, statement_aspect, statement_rise,
              statement_darton, statement_residence, statement_eccentricity)


def _statement_text(function) -> tuple[str, str]:
    number, text = " ".join(function.__doc__.split()).split(". ", 1)
    return number, text


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def paper_table(run_dirs, start_time: float | None = None) -> str:
    """The runs' and the statements' tables in Markdown (docs/validation.md); statistics from
    start_time (default: each run's analysis.start_time)."""
    entries = [evaluate_run(d, start_time) for d in run_dirs]
    cases = by_case(entries)
    lines = ["| run | the paper's case | sliding friction | statistics [s] | flow-through times L_x/U_in (paper) | "
             "lag-one correlation of batch means | converged | H/H0 | 1 - eps_bulk |",
             "|---|---|---|---|---|---|---|---|---|"]
    for e in entries:
        c, mu = e.convergence, e.run.params.friction
        lines.append(f"| {e.name} | {', '.join(pm.paper_cases(e.run)) or '–'} | "
                     f"{f'mu = {mu:g}' if mu > 0 else 'none'} | {c['duration']:.3g} | "
                     f"{_num(c['flow_throughs'], 3)} ({c['needed']:.0f}) | {_num(c['lag1'])} | "
                     f"{'yes' if c['converged'] else 'no'} | {_pm(*e.height)} | {_pm(*e.packing)} |")
    lines += ["", "| # | the paper (§5) | fluidbed | verdict |", "|---|---|---|---|"]
    for statement in STATEMENTS:
        number, text = _statement_text(statement)
        value, verdict = statement(cases)
        lines.append(f"| {number} | {_cell(text)} | {_cell(value)} | {_cell(verdict)} |")
    return "\n".join(lines) + "\n\n" + bubble_size_table(entries)


#: The smallest bubbles counted in the sensitivity table, in cells (D_e over the vertical spacing).
SMALLEST_BUBBLES = (0, 2, 3, 4, 6)


def bubble_size_table(entries: list[Entry], cells=SMALLEST_BUBBLES) -> str:
    """How the bubble measures of statements 5-9 move when the smallest voids are left out
    (compute.resolved_bubbles), in Markdown: one row per run and smallest D_e counted."""
    lines = ["| run | smallest D_e counted: cells (mm) | bubbles at once | mean D_e/H0 | log-normal sigma | "
             "KS distance | median aspect ratio | D_e/D_b (Darton) | c of U_B = c sqrt(g D_e) | b of U_B ~ D_e^b |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for e in entries:
        if e.run.bubbles is None or e.run.grid is None:
            continue
        h = float(e.run.grid.spacing[0])
        for n in cells:
            m = measured(e.name, resolved_bubbles(e.run, n * h)) if n else e
            b, r, s = m.bubbles or {}, m.rise or {}, m.summary["bubbles"] or {}
            lines.append(f"| {e.name} | {n} ({n * h * 1e3:.2f}) | {_num(s.get('mean_count', NAN), 3)} | "
                         f"{_num(b.get('mean', NAN))} | {_num(b.get('lognormal_sigma', NAN))} | "
                         f"{_num(b.get('lognormal_distance', NAN))} | {_num(b.get('aspect_median', NAN))} | "
                         f"{_num(m.darton)} | {_num(r.get('coefficient', NAN))} | {_num(r.get('exponent', NAN))} |")
    return "\n".join(lines) + "\n"
