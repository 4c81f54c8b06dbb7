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

import copy

import numpy as np

from .grid import Grid

DEFAULT_LEVEL_COUNT = 64
DEFAULT_MAX_TRACERS = 50_000


LIVE = ("row", "born", "position", "highest", "integral")


def _view(grid, view):
    """The block view the cloud works in: the whole grid on one process by default."""
    if view is not None:
        return view
    from ..parallel.block_view import BlockView

    return BlockView(grid)


class TracerCloud:
    """Tracers and their record. On several ranks (a BlockView of the rank's block given to
    emit and advance) each rank moves the live tracers in its block and hands them on to the
    block they enter; rank 0 draws the emissions and keeps the record of every tracer, from
    the crossings each rank reports at every call."""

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
        # live tracers: row in the record, emission time, position, highest height reached,
        # eps integral so far
        self.live = _no_tracers()

    @property
    def alive(self) -> int:
        """Live tracers held here (this rank's, on several ranks)."""
        return len(self.live["row"])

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

    def emit(self, time: float, velocity: np.ndarray, count: int, volume_fraction=None, view=None) -> int:
        """Release up to ``count`` tracers at the inlet, weighted by the inflow flux; fields of
        the view's block (the whole grid by default). Returns the count released (on rank 0)."""
        view = _view(self.grid, view)
        flux = np.maximum(np.asarray(velocity)[..., 0], 0.0)
        if volume_fraction is not None:
            flux = flux * np.asarray(volume_fraction)
        bottom = view.bottom_layer(flux)
        new = (self._draw(time, bottom[0], count) if view.root else None) or _no_tracers()
        released = len(new["row"])
        new = view.to_owners(new, view.owner(new["position"]))
        self.live = {k: np.concatenate([self.live[k], new[k]]) for k in LIVE}
        return released

    def _draw(self, time: float, flux: np.ndarray, count: int) -> dict | None:
        count = int(min(count, self.max_tracers - self._emitted))
        total = flux.sum()
        if count <= 0 or total <= 0:
            return None
        g = self.grid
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
        return {"row": np.arange(first, first + count), "born": np.full(count, float(time)),
                "position": position, "highest": np.zeros(count), "integral": np.zeros(count)}

    def advance(self, t0: float, t1: float, velocity_new, volume_fraction_new=None,
                velocity_old=None, volume_fraction_old=None, view=None) -> None:
        """Move the live tracers from t0 to t1; fields given at t1 (and optionally at t0), as
        the view's blocks (the whole grid by default). Collective on several ranks."""
        view = _view(self.grid, view)
        if t1 <= t0 or view.total(self.alive) == 0:
            return
        g = self.grid
        # sub-steps so that no tracer crosses more than cfl cells along any axis: a tracer then
        # stays within the ghost layer of its block over one sub-step
        fields = [np.asarray(velocity_new)] + ([np.asarray(velocity_old)] if velocity_old is not None else [])
        cells_per_time = view.maximum(max(np.abs(f[..., a]).max() / g.spacing[a]
                                          for f in fields for a in range(3) if g.cells[a] > 1))
        substeps = max(1, int(np.ceil(cells_per_time * (t1 - t0) / self.cfl)))
        # the new and old fields side by side, so that one set of corner weights serves both
        velocity = _side_by_side(view, velocity_new, velocity_old)
        eps = _side_by_side(view, volume_fraction_new, volume_fraction_old)
        h = (t1 - t0) / substeps
        bottom = g.lo[0]
        crossings = []
        for s in range(substeps):
            a0, a1 = s / substeps, (s + 1) / substeps
            tau0 = t0 + s * h
            x = self.live["position"]
            at_x = view.corners(x)
            k1 = _in_time(view.interpolate(velocity, x, at_x), a0, 3)
            k2 = _in_time(view.interpolate(velocity, x + h * k1), a1, 3)
            x_new = x + 0.5 * h * (k1 + k2)
            x_new[:, 0] = bottom + np.abs(x_new[:, 0] - bottom)  # reflect at the inlet plane
            if eps is not None:
                e0 = _in_time(view.interpolate(eps, x, at_x), a0, 1)[:, 0]
                e1 = _in_time(view.interpolate(eps, x_new), a1, 1)[:, 0]
            else:
                e0 = e1 = np.ones(len(x))
            crossings.append(self._crossings(x[:, 0] - bottom, x_new[:, 0] - bottom, tau0, h, e0, e1))
            self.live["integral"] = self.live["integral"] + 0.5 * h * (e0 + e1)
            self.live["position"] = g.wrap(x_new)
            self._retire()
            if view.several:  # within half a cell: into an adjacent block at most
                self.live = view.to_neighbours(self.live, view.owner(self.live["position"]))
        self._record(view, crossings)

    def _crossings(self, z0, z1, tau0, h, e0, e1) -> dict:
        """The levels first reached in one sub-step: row, level, time from emission and path
        integral at the crossing (linear within the sub-step)."""
        live = self.live
        lo = np.searchsorted(self.levels, live["highest"], side="right")
        hi = np.searchsorted(self.levels, z1, side="right")
        n_new = np.maximum(hi - lo, 0)
        tracer = np.repeat(np.arange(len(z0)), n_new)
        offset = np.arange(n_new.sum()) - np.repeat(np.cumsum(n_new) - n_new, n_new)
        level = lo[tracer] + offset
        dz = z1[tracer] - z0[tracer]
        f = np.clip((self.levels[level] - z0[tracer]) / np.where(dz > 0, dz, 1.0), 0.0, 1.0)
        e_cross = e0[tracer] + f * (e1[tracer] - e0[tracer])
        found = {"row": live["row"][tracer], "level": level,
                 "arrival": tau0 + f * h - live["born"][tracer],
                 "path": live["integral"][tracer] + 0.5 * f * h * (e0[tracer] + e_cross)}
        live["highest"] = np.maximum(live["highest"], z1)
        return found

    def _record(self, view, crossings: list) -> None:
        """The crossings of every rank written into the record (on rank 0)."""
        found = {k: np.concatenate([c[k] for c in crossings]) for k in ("row", "level", "arrival", "path")}
        found = view.ranks.gather_rows(found, by="row")
        if found is None:
            return
        row, level = found["row"].astype(np.intp), found["level"].astype(np.intp)
        self._arrival[row, level] = found["arrival"]
        self._path[row, level] = found["path"]

    def _retire(self):
        done = self.live["highest"] >= self.levels[-1]
        if done.any():
            self.live = {k: v[~done] for k, v in self.live.items()}

    def gathered(self, view) -> "TracerCloud | None":
        """The whole cloud on rank 0 as one process holds it (live tracers in emission order),
        for a checkpoint; None elsewhere. Collective."""
        live = view.ranks.gather_rows(self.live, by="row")  # one process holds them in row order
        if live is None:
            return None
        whole = copy.copy(self)
        whole.live = dict(live)
        return whole

    def localized(self, view) -> "TracerCloud":
        """This rank's share of a whole cloud (gathered): its live tracers; the record stays
        on rank 0 only."""
        share = copy.copy(self)
        mine = view.owner(self.live["position"]) == view.ranks.rank
        share.live = {k: v[mine] for k, v in self.live.items()}
        if not view.root:
            share._emitted = 0
            share._emission = np.zeros(0)
            share._arrival = share._path = np.zeros((0, len(self.levels)), dtype=np.float32)
        return share

    def results(self) -> dict:
        return {"levels": self.levels, "emission_time": self.emission_time,
                "arrival_time": self.arrival_time, "path_integral": self.path_integral}


def _no_tracers() -> dict:
    return {"row": np.zeros(0, dtype=np.intp), "born": np.zeros(0), "position": np.zeros((0, 3)),
            "highest": np.zeros(0), "integral": np.zeros(0)}


def _side_by_side(view, new, old):
    """The ghosted block of a field at t1 with its components, then those at t0 if given:
    (..., width) or (..., 2 width); None without a field."""
    if new is None:
        return None
    blocks = [view.ghosted(f) for f in (new, old) if f is not None]
    return np.concatenate([b.reshape(b.shape[:3] + (-1,)) for b in blocks], axis=-1)


def _in_time(values, alpha: float, width: int):
    """The field at the fraction alpha of the interval, linear between t0 and t1, from the
    values interpolated side by side (``_side_by_side``): those at t1 when t0's are absent."""
    new = values[:, :width]
    if values.shape[1] == width or alpha >= 1.0:
        return new
    return (1.0 - alpha) * values[:, width:] + alpha * new


def residence_times(results: dict, height: float, emitted_before: float | None = None,
                    emitted_after: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """t_res to reach ``height`` (from the bottom) and <eps>_t of Eq. 23, per arrived tracer.

    Between two recorded levels the arrival time and the path integral are interpolated
    linearly in height. emitted_before: keep only the tracers emitted before this time; tracers
    emitted near the end of a run have not all arrived, and keeping them would bias the
    distribution towards short times. emitted_after: keep only the tracers emitted from this
    time on (the statistics' start: a tracer emitted in the start-up transient crossed another
    bed).
    """
    levels = np.asarray(results["levels"])
    arrival = np.asarray(results["arrival_time"], dtype=float)
    integral = np.asarray(results["path_integral"], dtype=float)
    emission = np.asarray(results["emission_time"])
    keep = np.ones(len(emission), dtype=bool)
    if emitted_before is not None:
        keep &= emission < emitted_before
    if emitted_after is not None:
        keep &= emission >= emitted_after
    arrival, integral = arrival[keep], integral[keep]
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
