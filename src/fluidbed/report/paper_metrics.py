"""The numbers the paper's Section 5 statements are checked on (``paper``), one run at a time:
which of the paper's cases a run is, how far its statistics have converged, and the bubble,
rise-velocity, Darton and residence-time measures behind statements 4-11."""

from __future__ import annotations

import numpy as np
from scipy import stats

from ..analysis.batch_means import batch_mean
from ..analysis.correlations import darton_bubble_diameter
from ..analysis.residence_time import conditional_mean
from .run_data import default_catchment_area

#: Table 2: the 2-D cases by (U_in / U_mf, L_y [m]); R3 is P4.
TABLE_2 = {"P1": (5.0, 0.05), "P2": (5.0, 0.0625), "P3": (5.0, 0.075), "P4": (5.0, 0.15),
           "P5": (5.0, 0.3), "R1": (3.75, 0.15), "R2": (4.0, 0.15), "R3": (5.0, 0.15),
           "R4": (7.0, 0.15), "R5": (9.0, 0.15)}

#: Flow-through times L_x / U_in the paper needed for converged statistics (§5.2).
PAPER_FLOW_THROUGHS = {2: 25.0, 3: 8.0}


def independent_batches(lag1: float, batches: int) -> bool:
    """Whether batch means look independent: a lag-one correlation within two of its standard
    errors of zero (1 / sqrt(batches) for independent means), the usual check of batch means."""
    return bool(np.isfinite(lag1) and abs(lag1) < 2.0 / np.sqrt(batches))


def paper_cases(run) -> list[str]:
    """The paper's cases a run is (by dimension, U_in / U_mf and width): e.g. ["P4", "R3"];
    none for a run of frictional particles (the paper's are frictionless)."""
    if run.params.friction > 0.0:
        return []
    factor = run.params.inlet_velocity / run.params.minimum_fluidization_velocity
    if run.dimension == 3:
        return ["3D"] if np.isclose(factor, 5.0, rtol=1e-3) else []
    width = float(run.grid.length[1]) if run.grid is not None else float("nan")
    return sorted(name for name, (f, w) in TABLE_2.items()
                  if np.isclose(factor, f, rtol=1e-3) and np.isclose(width, w, rtol=1e-3))


def convergence(run) -> dict:
    """Flow-through times L_x / U_in of statistics and the lag-one correlation of the bed
    height's batch means; converged when the paper's count is reached and the batches are
    independent (``independent_batches``)."""
    t = np.asarray(run.bed_height.times, dtype=float)
    h = np.asarray(run.bed_height.heights, dtype=float)
    kept = t >= run.start_time
    duration = float(t[kept][-1] - run.start_time) if kept.any() else 0.0
    length = float(run.grid.length[0]) if run.grid is not None else float("nan")
    flows = duration * run.params.inlet_velocity / length
    batches = batch_mean(h[kept])
    needed = PAPER_FLOW_THROUGHS[run.dimension]
    independent = independent_batches(batches["lag1"], max(batches["batches"], 1))
    return {"duration": duration, "flow_throughs": flows, "needed": needed, "lag1": batches["lag1"],
            "converged": bool(flows >= needed and independent)}


def bubble_measures(run) -> dict | None:
    """Bubble sizes after the start: D_e / H0 mean, spread and 95th percentile, a log-normal fit
    (shape sigma and the Kolmogorov-Smirnov distance of the fit), the median aspect ratio and
    the median height of the tracks' first positions over the mean bed height."""
    if run.bubbles is None:
        return None
    d, aspect = _bubbles_after_start(run, "equivalent_diameter", "aspect_ratio")
    d = d / run.params.initial_bed_height
    if d.size < 5:
        return None
    shape, _, scale = stats.lognorm.fit(d, floc=0.0)
    distance = stats.kstest(d, "lognorm", args=(shape, 0.0, scale)).statistic
    return {"count": int(d.size), "mean": float(d.mean()), "std": float(d.std()),
            "p95": float(np.percentile(d, 95)), "lognormal_sigma": float(shape),
            "lognormal_distance": float(distance),
            "aspect_median": float(np.nanmedian(aspect)) if np.isfinite(aspect).any() else float("nan"),
            "birth_height": _birth_height(run)}


def _bubbles_after_start(run, *columns) -> list[np.ndarray]:
    """The bubbles' columns, for the bubbles found from the statistics' start on."""
    kept = np.asarray(run.bubbles["time"]) >= run.start_time
    return [np.asarray(run.bubbles[name])[kept] for name in columns]


def _birth_height(run) -> float:
    """Median first height of the tracks that start after the statistics' start, over the mean
    bed height (where bubbles form)."""
    heights = [t.centres[0][0] for t in run.tracks if t.times[0] >= run.start_time]
    bed = run.bed_height.summary(run.start_time)["mean"]
    if not heights or not np.isfinite(bed) or bed <= 0:
        return float("nan")
    return float(np.median(heights) - (run.grid.lo[0] if run.grid is not None else 0.0)) / bed


def rise_measures(rise: dict | None, gravity: float) -> dict | None:
    """U_B against D_e (Fig. 20): c of the least-squares fit U_B = c sqrt(g D_e) (Eq. 33 has
    0.71), and b of U_B ~ D_e^b on the rising samples (0.5: proportional to sqrt(D_e)), each
    with its standard error."""
    if rise is None or len(rise["rise_velocity"]) < 10:
        return None
    u, d = np.asarray(rise["rise_velocity"]), np.asarray(rise["equivalent_diameter"])
    x = np.sqrt(gravity * d)
    c = float(np.sum(u * x) / np.sum(x * x))
    c_error = float(np.sqrt(np.sum((u - c * x) ** 2) / (len(u) - 1) / np.sum(x * x)))
    up = (u > 0) & (d > 0)
    fit = stats.linregress(np.log(d[up]), np.log(u[up])) if up.sum() >= 10 else None
    return {"samples": int(len(u)), "coefficient": c, "coefficient_error": c_error,
            "exponent": float(fit.slope) if fit else float("nan"),
            "exponent_error": float(fit.stderr) if fit else float("nan")}


def darton_ratio(run, bed_height: float) -> float:
    """The mean over height bins inside the bed (between 0.2 and 0.8 of its mean height) of the
    number-averaged D_e over Darton's D_b at the same height (Eq. 34): below 1 when the
    bubbles are smaller than the correlation's."""
    if run.bubbles is None or not np.isfinite(bed_height):
        return float("nan")
    centres, d = _bubbles_after_start(run, "centre", "equivalent_diameter")
    h = centres[:, 0] - (run.grid.lo[0] if run.grid is not None else 0.0)
    centre, mean, count = conditional_mean(h, d, bins=10, value_range=(0.2 * bed_height, 0.8 * bed_height))
    p = run.params
    ok = count >= 5
    if not ok.any():
        return float("nan")
    reference = darton_bubble_diameter(centre[ok], p.inlet_velocity, p.minimum_fluidization_velocity,
                                       default_catchment_area(p, run.grid), p.gravity)
    return float(np.mean(mean[ok] / reference))


def residence_measures(summary) -> dict | None:
    """Residence times to the mean bed height over t_bulk (spread: 10th and 90th percentiles)
    and the Spearman correlation of t_res with the path-averaged eps_f (Fig. 13: negative when
    tracers through dilute regions arrive sooner), from the run's summary; None with fewer than
    20 tracers."""
    residence = summary["residence"]
    return residence if residence is not None and residence["tracers"] >= 20 else None


def volume_fraction_profile(run) -> tuple | None:
    """(x / H0, mean eps_f, its batch-means error) from the gas profiles (their own
    ``volume_fraction_mean_error``: NaN where too few blocks were completed)."""
    g = run.gas_profiles
    if g is None:
        return None
    x = np.asarray(g["height"]) / run.params.initial_bed_height
    error = np.asarray(g.get("volume_fraction_mean_error", np.full(len(x), np.nan)), dtype=float)
    return x, np.asarray(g["volume_fraction_mean"]), error


def prolate_share(run) -> float | None:
    """The share of 3-D bubbles (after the start) whose middle axis b is nearer the shortest c
    than the longest a, from Eqs. 31-32 (b/a = sqrt(1 - ecc_e^2), c/a = sqrt(1 - ecc_m^2)):
    tubular and prolate shapes, against oblate ones."""
    if run.bubbles is None or run.dimension != 3:
        return None
    e_m, e_e = _bubbles_after_start(run, "eccentricity_meridional", "eccentricity_equatorial")
    ok = np.isfinite(e_m) & np.isfinite(e_e)
    if ok.sum() < 5:
        return None
    b_a, c_a = np.sqrt(1.0 - e_e[ok] ** 2), np.sqrt(1.0 - e_m[ok] ** 2)
    return float(np.mean(2.0 * b_a < 1.0 + c_a))
