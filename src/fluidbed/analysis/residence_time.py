"""Gas residence time from massless tracers (§5.3, Eq. 23, Figs. 11-13).

Tracers are emitted at the inlet plane x = 0, at lateral positions drawn with a probability
proportional to the inflow flux eps_f u_x of the bottom cells (uniform within a cell), and move
with the gas velocity interpolated trilinearly to their position. Between two calls the field is
taken linear in time and the tracers advance with Heun's second-order scheme (exact in a uniform
flow), sub-stepped so that a tracer moves at most ``cfl`` cells per sub-step.

Because the mean bed height H is known only at the end of a run, each tracer records the time
at which it first reaches each of a set of heights ("levels", the top of the box included) and
the integral of eps_f along its path up to there; a crossing inside a sub-step is located by
linear interpolation. ``residence_times`` then reads t_res and the path-averaged
<eps>_t = (1 / t_res) int_0^t_res eps_f(x_tracer(t)) dt (Eq. 23) at any height.
"""

from __future__ import annotations

import numpy as np

from .grid import Grid, interpolate

DEFAULT_LEVEL_COUNT = 64
DEFAULT_MAX_TRACERS = 50_000


class TracerCloud:
    def __init__(self, grid: Grid, levels=None, seed: int = 0,
                 max_tracers: int = DEFAULT_MAX_TRACERS, cfl: float = 0.5):
        self.grid = grid
        top = float(grid.length[0])
        if levels is None:
            levels = np.linspace(top / DEFAULT_LEVEL_COUNT, top, DEFAULT_LEVEL_COUNT)
        self.levels = np.unique(np.clip(np.asarray(levels, dtype=float), 0.0, top))
        if self.levels[-1] < top:
            self.levels = np.append(self.levels, top)
        self.rng = np.random.default_rng(seed)
        self.max_tracers = int(max_tracers)
        self.cfl = float(cfl)
        # per emitted tracer, in blocks grown geometrically: emission time, first arrival time
        # at each level (from emission) and the eps_f path integral up to it (float32 halves
        # the memory; 7 digits are ample for statistics)
        self._emitted = 0
        self._emission = np.zeros(0)
        self._arrival = np.zeros((0, len(self.levels)), dtype=np.float32)
        self._path = np.zeros((0, len(self.levels)), dtype=np.float32)
        # live tracers: row in the record, position, highest height reached, eps integral so far
        self._row = np.zeros(0, dtype=np.intp)
        self._position = np.zeros((0, 3))
        self._highest = np.zeros(0)
        self._integral = np.zeros(0)

    @property
    def alive(self) -> int:
        return len(self._row)

    @property
    def emission_time(self) -> np.ndarray:
        return self._emission[:self._emitted]

    @property
    def arrival_time(self) -> np.ndarray:
        return self._arrival[:self._emitted]

    @property
    def path_integral(self) -> np.ndarray:
        return self._path[:self._emitted]

    def _reserve(self, n: int) -> None:
        if n <= len(self._emission):
            return
        size = min(max(n, 2 * len(self._emission), 1024), max(n, self.max_tracers))
        grow = size - len(self._emission)
        k = len(self.levels)
        self._emission = np.concatenate([self._emission, np.zeros(grow)])
        self._arrival = np.vstack([self._arrival, np.full((grow, k), np.nan, np.float32)])
        self._path = np.vstack([self._path, np.full((grow, k), np.nan, np.float32)])

    def emit(self, time: float, velocity: np.ndarray, count: int, volume_fraction=None) -> int:
        """Release up to ``count`` tracers at the inlet, weighted by the inflow flux."""
        count = int(min(count, self.max_tracers - self._emitted))
        if count <= 0:
            return 0
        g = self.grid
        flux = np.maximum(np.asarray(velocity)[0, :, :, 0], 0.0)
        if volume_fraction is not None:
            flux = flux * np.asarray(volume_fraction)[0]
        total = flux.sum()
        if total <= 0:
            return 0
        cell = self.rng.choice(flux.size, size=count, p=(flux / total).ravel())
        j, k = np.unravel_index(cell, flux.shape)
        position = np.empty((count, 3))
        position[:, 0] = g.lo[0]
        position[:, 1] = g.lo[1] + (j + self.rng.random(count)) * g.spacing[1]
        position[:, 2] = g.lo[2] + (k + self.rng.random(count)) * g.spacing[2]
        first = self._emitted
        self._reserve(first + count)
        self._emission[first:first + count] = float(time)
        self._emitted += count
        self._row = np.append(self._row, np.arange(first, first + count))
        self._position = np.vstack([self._position, position])
        self._highest = np.append(self._highest, np.zeros(count))
        self._integral = np.append(self._integral, np.zeros(count))
        return count

    def _sample(self, field_old, field_new, alpha, points):
        new = interpolate(self.grid, field_new, points)
        if field_old is None or alpha >= 1.0:
            return new
        return (1.0 - alpha) * interpolate(self.grid, field_old, points) + alpha * new

    def advance(self, t0: float, t1: float, velocity_new, volume_fraction_new=None,
                velocity_old=None, volume_fraction_old=None) -> None:
        """Move the live tracers from t0 to t1; fields given at t1 (and optionally at t0)."""
        if self.alive == 0 or t1 <= t0:
            return
        g = self.grid
        # sub-steps so that no tracer crosses more than cfl cells along any axis
        fields = [np.asarray(velocity_new)] + ([np.asarray(velocity_old)] if velocity_old is not None else [])
        cells_per_time = max(np.abs(f[..., a]).max() / g.spacing[a]
                             for f in fields for a in range(3) if g.cells[a] > 1)
        substeps = max(1, int(np.ceil(cells_per_time * (t1 - t0) / self.cfl)))
        h = (t1 - t0) / substeps
        bottom = g.lo[0]
        for s in range(substeps):
            a0, a1 = s / substeps, (s + 1) / substeps
            tau0 = t0 + s * h
            x = self._position
            k1 = self._sample(velocity_old, velocity_new, a0, x)
            k2 = self._sample(velocity_old, velocity_new, a1, x + h * k1)
            x_new = x + 0.5 * h * (k1 + k2)
            x_new[:, 0] = bottom + np.abs(x_new[:, 0] - bottom)  # reflect at the inlet plane
            if volume_fraction_new is not None:
                e0 = self._sample(volume_fraction_old, volume_fraction_new, a0, x)
                e1 = self._sample(volume_fraction_old, volume_fraction_new, a1, x_new)
            else:
                e0 = e1 = np.ones(len(x))
            self._record_crossings(x[:, 0] - bottom, x_new[:, 0] - bottom, tau0, h, e0, e1)
            self._integral += 0.5 * h * (e0 + e1)
            self._position = g.wrap(x_new)
            self._retire()

    def _record_crossings(self, z0, z1, tau0, h, e0, e1):
        lo = np.searchsorted(self.levels, self._highest, side="right")
        hi = np.searchsorted(self.levels, z1, side="right")
        n_new = np.maximum(hi - lo, 0)
        if n_new.sum():
            tracer = np.repeat(np.arange(len(z0)), n_new)
            offset = np.arange(n_new.sum()) - np.repeat(np.cumsum(n_new) - n_new, n_new)
            level = lo[tracer] + offset
            dz = z1[tracer] - z0[tracer]
            f = np.clip((self.levels[level] - z0[tracer]) / np.where(dz > 0, dz, 1.0), 0.0, 1.0)
            row = self._row[tracer]
            self.arrival_time[row, level] = tau0 + f * h - self.emission_time[row]
            e_cross = e0[tracer] + f * (e1[tracer] - e0[tracer])
            self.path_integral[row, level] = (self._integral[tracer]
                                              + 0.5 * f * h * (e0[tracer] + e_cross))
        self._highest = np.maximum(self._highest, z1)

    def _retire(self):
        done = self._highest >= self.levels[-1]
        if done.any():
            keep = ~done
            self._row, self._position = self._row[keep], self._position[keep]
            self._highest, self._integral = self._highest[keep], self._integral[keep]

    def results(self) -> dict:
        return {"levels": self.levels, "emission_time": self.emission_time,
                "arrival_time": self.arrival_time, "path_integral": self.path_integral}


def residence_times(results: dict, height: float, emitted_before: float | None = None
                    ) -> tuple[np.ndarray, np.ndarray]:
    """t_res to reach ``height`` (from the bottom) and <eps>_t of Eq. 23, per arrived tracer.

    Between two recorded levels the arrival time and the path integral are interpolated
    linearly in height. emitted_before: keep only the tracers emitted before this time; tracers
    emitted near the end of a run have not all arrived, and keeping them would bias the
    distribution towards short times.
    """
    levels = np.asarray(results["levels"])
    arrival = np.asarray(results["arrival_time"], dtype=float)
    integral = np.asarray(results["path_integral"], dtype=float)
    if emitted_before is not None:
        early = np.asarray(results["emission_time"]) < emitted_before
        arrival, integral = arrival[early], integral[early]
    if arrival.size == 0:
        return np.zeros(0), np.zeros(0)
    k = int(np.clip(np.searchsorted(levels, height, side="left"), 0, len(levels) - 1))
    if np.isclose(levels[k], height):
        t, i = arrival[:, k], integral[:, k]
    elif k == 0:  # below the first level: from the inlet (t = 0, integral 0) to that level
        w = height / levels[0]
        t, i = w * arrival[:, 0], w * integral[:, 0]
    else:
        w = (height - levels[k - 1]) / (levels[k] - levels[k - 1])
        t = (1 - w) * arrival[:, k - 1] + w * arrival[:, k]
        i = (1 - w) * integral[:, k - 1] + w * integral[:, k]
    arrived = np.isfinite(t) & (t > 0)
    return t[arrived], i[arrived] / t[arrived]


def residence_time_pdf(residence_time, bulk_time: float, bins=40, value_range=None):
    """PDF of t_res / t_bulk (Figs. 11-12): (bin centres, density)."""
    r = np.asarray(residence_time) / bulk_time
    if r.size == 0:
        return np.zeros(0), np.zeros(0)
    density, edges = np.histogram(r, bins=bins, range=value_range, density=True)
    return 0.5 * (edges[1:] + edges[:-1]), density


def conditional_mean(condition, value, bins=20, value_range=None):
    """Ensemble average of ``value`` in bins of ``condition`` (Fig. 13: {t_res} vs <eps>_t).

    Returns (bin centres, mean, count); empty bins give NaN.
    """
    c = np.asarray(condition, dtype=float)
    v = np.asarray(value, dtype=float)
    if c.size == 0:
        return np.zeros(0), np.zeros(0), np.zeros(0, dtype=int)
    count, edges = np.histogram(c, bins=bins, range=value_range)
    total, _ = np.histogram(c, bins=edges, weights=v)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(count > 0, total / np.maximum(count, 1), np.nan)
    return 0.5 * (edges[1:] + edges[:-1]), mean, count
