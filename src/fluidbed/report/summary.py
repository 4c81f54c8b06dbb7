"""Headline numbers of a run: bed height, bed volume fraction, bubbles, residence-time spread."""

from __future__ import annotations

import numpy as np
from scipy import stats

from ..analysis.batch_means import batch_mean, batch_mean_in_time
from ..analysis.correlations import bulk_residence_time
from ..analysis.residence_time import residence_times
from ..analysis.tracking import filter_tracks, rise_velocities

#: Tracers emitted within this many bulk times of the end are left out: not all of them have
#: arrived, and keeping them would bias the distribution towards short times.
CENSORING_BULK_TIMES = 3.0


def bed_mean_volume_fraction(run, bed_height: float) -> float:
    """eps_bulk: the mean gas volume fraction below the bed height (from the gas profile)."""
    g = run.gas_profiles
    if g is None or not np.isfinite(bed_height):
        return float("nan")
    return _below(np.asarray(g["height"]), np.asarray(g["volume_fraction_mean"]), bed_height)


def bed_mean_volume_fraction_error(run, bed_height: float) -> float:
    """The batch-means error of eps_bulk, from the gas profiles' block means (NaN without)."""
    g = run.gas_profiles
    if g is None or "block_volume_fraction" not in g or not np.isfinite(bed_height):
        return float("nan")
    x = np.asarray(g["height"])
    per_block = [_below(x, eps, bed_height) for eps in np.asarray(g["block_volume_fraction"])]
    return batch_mean(per_block)["error"]


def _below(height: np.ndarray, eps: np.ndarray, bed_height: float) -> float:
    inside = (height <= bed_height) & np.isfinite(eps)
    return float(eps[inside].mean()) if inside.any() else float("nan")


def residence_time_sample(run, summary) -> dict | None:
    """t_res to the mean bed height and to the top, and <eps>_t, for the unbiased tracers."""
    if run.tracers is None or not np.isfinite(summary["bed_height"]["mean"]):
        return None
    height = summary["bed_height"]["mean"]
    bulk = bulk_residence_time(height, run.params.inlet_velocity)
    emission = np.asarray(run.tracers["emission_time"])
    emission = emission[emission >= run.start_time]
    if emission.size == 0:
        return None
    last = emission.max() - CENSORING_BULK_TIMES * bulk
    if (emission < last).sum() < 10:
        last = None  # a short run: keep everything, and say so
    window = {"emitted_before": last, "emitted_after": run.start_time}
    bed, path_eps = residence_times(run.tracers, height, **window)
    top_height = float(np.asarray(run.tracers["levels"])[-1])
    top, _ = residence_times(run.tracers, top_height, **window)
    return {"bed": bed, "path_eps": path_eps, "top": top, "bulk_time": bulk,
            "censored": last is not None}


def _rank_correlation(path_eps, residence) -> float:
    """Spearman's correlation of t_res with <eps>_t (Fig. 13's trend: negative when tracers
    through dilute regions arrive sooner); NaN when either does not vary."""
    if len(residence) < 3 or np.ptp(path_eps) == 0 or np.ptp(residence) == 0:
        return float("nan")
    return float(stats.spearmanr(path_eps, residence).statistic)


def summarise(run) -> dict:
    """The headline numbers; "error" entries are batch-means standard errors of the means
    (fluidbed.analysis.batch_means), NaN where a run is too short for them."""
    bed = run.bed_height.summary(run.start_time)
    times = np.asarray(run.bed_height.times)
    heights = np.asarray(run.bed_height.heights)
    bed["error"] = batch_mean(heights[times >= run.start_time])["error"] if times.size else float("nan")
    out = {"bed_height": bed, "bed_volume_fraction": bed_mean_volume_fraction(run, bed["mean"]),
           "bed_volume_fraction_error": bed_mean_volume_fraction_error(run, bed["mean"])}
    rt = residence_time_sample(run, out)
    out["residence"] = None
    if rt is not None and len(rt["bed"]):
        r = rt["bed"] / rt["bulk_time"]
        out["residence"] = {"tracers": int(len(r)), "mean": float(r.mean()), "std": float(r.std()),
                            "p10": float(np.percentile(r, 10)), "p90": float(np.percentile(r, 90)),
                            "bulk_time": rt["bulk_time"],
                            "spearman": _rank_correlation(rt["path_eps"], r)}
    out["bubbles"] = None
    out["rise"] = None
    b = run.bubbles
    if b is not None and run.bubble_times is not None and len(run.bubble_times):
        t = np.asarray(b["time"])
        search = np.asarray(run.bubble_times)
        search = search[search >= run.start_time]
        sel = t >= run.start_time
        # bubbles carry the exact time of the search that found them
        counts = np.bincount(np.searchsorted(search, t[sel]), minlength=search.size)[:search.size]
        d = np.asarray(b["equivalent_diameter"])[sel]
        end = float(search[-1]) if search.size else run.start_time
        out["bubbles"] = {
            "mean_count": float(counts.mean()) if counts.size else float("nan"),
            "std_count": float(counts.std()) if counts.size else float("nan"),
            "count_error": batch_mean(counts)["error"],
            "mean_diameter": float(d.mean()) if d.size else float("nan"),
            "std_diameter": float(d.std()) if d.size else float("nan"),
            "diameter_error": batch_mean_in_time(t[sel], d, run.start_time, end)["error"],
            "found": int(d.size), "searches": int(search.size)}
        tracks = [t for t in run.tracks if len(t) and t.times[0] >= run.start_time]
        if run.grid is not None and tracks:
            out["rise"] = rise_velocities(filter_tracks(tracks, min_points=3, min_net_rise=0.0), run.grid)
    return out
