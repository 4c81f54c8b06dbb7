"""Cross-section and time-averaged profiles versus height (§5.2, Figs. 5, 8, 10).

Gas statistics average every cell of an x-layer over the lateral directions and over time
(one sample per call after ``start_time``); a fluctuation is taken about the layer's mean over
the whole sample, so ``rms(q) = sqrt(<q^2> - <q>^2)`` and ``<a'b'> = <ab> - <a><b>``.
Particle statistics bin the particles by height and average over the particles found in each
bin, so that a bin seen by few particles is not diluted by empty cells (honest in the
freeboard); the gas volume fraction at a particle is interpolated to its centre.

The accumulators hold plain sums, so two of them can be added and their state saved. The gas
accumulator also keeps the mean eps_f and axial gas velocity profiles of each block of
``block_samples`` consecutive samples, from which the profiles' batch-means errors follow
(``fluidbed.analysis.batch_means``).
"""

from __future__ import annotations

import numpy as np

from .batch_means import DEFAULT_BATCHES
from .grid import Grid

#: Samples per block of the gas profiles' block means (the batches are formed from blocks).
DEFAULT_BLOCK_SAMPLES = 20

#: Default thresholds on eps_f for the conditioned axial gas velocity (Fig. 8k, 8l). The paper
#: gives none: below 0.6 is denser than the initial lattice packing, above 0.85 is the bubble
#: cut-off of §5.4.
DEFAULT_LOW_THRESHOLD = 0.6
DEFAULT_HIGH_THRESHOLD = 0.85


def _safe_divide(num, den):
    den = np.asarray(den, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num / np.where(den > 0, den, 1.0), np.nan)


def _rms(sum_sq, total, count):
    mean = _safe_divide(total, count)
    return np.sqrt(np.maximum(_safe_divide(sum_sq, count) - mean**2, 0.0))


class _Convergence:
    """Change of the key profiles over the last window of samples (convergence indicator)."""

    def __init__(self, window: int):
        self.window = int(window)
        self.previous = None
        self.value = np.nan

    def update(self, samples: int, profile: np.ndarray):
        if self.window <= 0 or samples % self.window != 0:
            return
        if self.previous is not None:
            scale = np.nanmax(np.abs(profile)) if np.any(np.isfinite(profile)) else 0.0
            diff = np.nanmax(np.abs(profile - self.previous)) if np.any(np.isfinite(profile)) else np.nan
            self.value = float(diff / scale) if scale > 0 else float("nan")
        self.previous = profile.copy()


class GasProfileAccumulator:
    """Layer-by-layer sums of the gas fields; ``profiles()`` turns them into Fig. 8 curves."""

    SUMS = ("count", "eps", "eps2", "u", "u2", "eps_u", "u_low", "count_low", "u_high", "count_high")

    def __init__(self, grid: Grid, start_time: float = 0.0,
                 low_threshold: float = DEFAULT_LOW_THRESHOLD,
                 high_threshold: float = DEFAULT_HIGH_THRESHOLD,
                 convergence_window: int = 20, block_samples: int = DEFAULT_BLOCK_SAMPLES):
        self.grid = grid
        self.start_time = float(start_time)
        self.low_threshold = float(low_threshold)
        self.high_threshold = float(high_threshold)
        nx = grid.cells[0]
        self.block_samples = int(block_samples)
        self._block = {"count": np.zeros(nx), "eps": np.zeros(nx), "u": np.zeros(nx)}
        self.block_volume_fraction = []  # mean eps_f profile of each completed block
        self.block_axial_velocity = []
        self.samples = 0
        self.count = np.zeros(nx)
        self.eps = np.zeros(nx)
        self.eps2 = np.zeros(nx)
        self.u = np.zeros((nx, 3))
        self.u2 = np.zeros((nx, 3))
        self.eps_u = np.zeros((nx, 3))
        self.u_low = np.zeros(nx)
        self.count_low = np.zeros(nx)
        self.u_high = np.zeros(nx)
        self.count_high = np.zeros(nx)
        self._convergence = _Convergence(convergence_window)

    def add(self, time: float, volume_fraction: np.ndarray, velocity: np.ndarray) -> bool:
        """Accumulate one sample; returns False (and ignores it) before ``start_time``."""
        if time < self.start_time:
            return False
        return self.add_sums(time, self.layer_sums(volume_fraction, velocity))

    def layer_sums(self, volume_fraction: np.ndarray, velocity: np.ndarray, first_layer: int = 0) -> dict:
        """One sample's sums per x layer of the whole grid from a block of cells whose first
        layer is ``first_layer`` (the whole grid by default): the sums of several blocks add
        up to those of the whole grid."""
        eps = np.asarray(volume_fraction, dtype=float)
        u = np.asarray(velocity, dtype=float)
        lateral = (1, 2)
        out = {k: np.zeros_like(getattr(self, k)) for k in self.SUMS}
        rows = slice(first_layer, first_layer + eps.shape[0])
        out["count"][rows] = eps.shape[1] * eps.shape[2]
        out["eps"][rows] = eps.sum(axis=lateral)
        out["eps2"][rows] = (eps * eps).sum(axis=lateral)
        out["u"][rows] = u.sum(axis=lateral)
        out["u2"][rows] = (u * u).sum(axis=lateral)
        out["eps_u"][rows] = (eps[..., None] * u).sum(axis=lateral)
        low = eps < self.low_threshold
        high = eps > self.high_threshold
        out["u_low"][rows] = np.where(low, u[..., 0], 0.0).sum(axis=lateral)
        out["count_low"][rows] = low.sum(axis=lateral)
        out["u_high"][rows] = np.where(high, u[..., 0], 0.0).sum(axis=lateral)
        out["count_high"][rows] = high.sum(axis=lateral)
        return out

    def add_sums(self, time: float, sums: dict) -> bool:
        """Accumulate one sample given as its layer sums (layer_sums, added over blocks)."""
        if time < self.start_time:
            return False
        for k in self.SUMS:
            setattr(self, k, getattr(self, k) + sums[k])
        self.samples += 1
        self._add_to_block(sums)
        self._convergence.update(self.samples, _safe_divide(self.eps, self.count))
        return True

    def _add_to_block(self, sums: dict) -> None:
        block = self._block
        block["count"] += sums["count"]
        block["eps"] += sums["eps"]
        block["u"] += sums["u"][:, 0]
        if self.samples % self.block_samples == 0:
            self.block_volume_fraction.append(_safe_divide(block["eps"], block["count"]))
            self.block_axial_velocity.append(_safe_divide(block["u"], block["count"]))
            for v in block.values():
                v[:] = 0.0

    def mean_errors(self, batches: int = DEFAULT_BATCHES) -> dict:
        """Batch-means standard errors of the mean eps_f and axial gas velocity profiles, from
        the completed blocks (NaN with fewer than 2 blocks per batch)."""
        out = {}
        for name, blocks in (("volume_fraction", self.block_volume_fraction),
                             ("axial_velocity", self.block_axial_velocity)):
            per_batch = len(blocks) // batches
            if per_batch < 2:
                out[name] = np.full(self.grid.cells[0], np.nan)
                continue
            means = np.asarray(blocks[:per_batch * batches]).reshape(batches, per_batch, -1).mean(axis=1)
            out[name] = means.std(axis=0, ddof=1) / np.sqrt(batches)
        return out

    @property
    def convergence(self) -> float:
        """Largest change of the mean eps_f profile over the last window, relative to its max."""
        return self._convergence.value

    def profiles(self) -> dict:
        c = self.count
        mean_eps = _safe_divide(self.eps, c)
        mean_u = _safe_divide(self.u, c[:, None])
        return {
            "height": self.grid.centres(0) - self.grid.lo[0],
            "samples": self.samples,
            "volume_fraction_mean": mean_eps,
            "volume_fraction_rms": _rms(self.eps2, self.eps, c),
            "gas_velocity_mean": mean_u,  # (nx, 3): axial, then the two cross-stream components
            "gas_velocity_rms": _rms(self.u2, self.u, c[:, None]),
            # <eps_f' u_g'>: Fig. 8g (axial component)
            "volume_fraction_gas_velocity_correlation": _safe_divide(self.eps_u, c[:, None])
            - mean_eps[:, None] * mean_u,
            # <eps_f u_g>: the superficial velocity, constant in x when mass is conserved (Fig. 8b)
            "superficial_velocity_mean": _safe_divide(self.eps_u, c[:, None]),
            "gas_axial_velocity_low": _safe_divide(self.u_low, self.count_low),
            "gas_axial_velocity_high": _safe_divide(self.u_high, self.count_high),
            "low_threshold": self.low_threshold,
            "high_threshold": self.high_threshold,
            "convergence": self.convergence,
            **self._block_profiles(),
        }

    def _block_profiles(self) -> dict:
        errors = self.mean_errors()
        nx = self.grid.cells[0]
        return {"volume_fraction_mean_error": errors["volume_fraction"],
                "axial_velocity_mean_error": errors["axial_velocity"],
                "block_samples": self.block_samples,
                # (blocks, nx): the means of each block, for errors of quantities derived from them
                "block_volume_fraction": np.asarray(self.block_volume_fraction).reshape(-1, nx),
                "block_axial_velocity": np.asarray(self.block_axial_velocity).reshape(-1, nx)}

    def state(self) -> dict:
        out = {f"sum_{k}": getattr(self, k) for k in self.SUMS}
        out["samples"] = self.samples
        return out


class ParticleProfileAccumulator:
    """Particle statistics binned by height: mean and rms velocity, <eps_f' u_p'> (Fig. 8c, h-j)."""

    SUMS = ("count", "u", "u2", "eps", "eps2", "eps_u", "eps_count")

    def __init__(self, bin_edges: np.ndarray, start_time: float = 0.0, bottom: float = 0.0,
                 convergence_window: int = 20):
        self.bin_edges = np.asarray(bin_edges, dtype=float)
        self.start_time = float(start_time)
        self.bottom = float(bottom)
        nb = len(self.bin_edges) - 1
        self.samples = 0
        self.count = np.zeros(nb)
        self.u = np.zeros((nb, 3))
        self.u2 = np.zeros((nb, 3))
        self.eps = np.zeros(nb)
        self.eps2 = np.zeros(nb)
        self.eps_u = np.zeros((nb, 3))
        self.eps_count = np.zeros(nb)
        self._convergence = _Convergence(convergence_window)

    def add(self, time, position, velocity, volume_fraction_at_particles=None) -> bool:
        if time < self.start_time:
            return False
        return self.add_sums(time, self.bin_sums(position, velocity, volume_fraction_at_particles))

    def bin_sums(self, position, velocity, volume_fraction_at_particles=None) -> dict:
        """One sample's sums per height bin over these particles (the sums of every rank's
        particles add up to those of all)."""
        x = np.asarray(position)[:, 0] - self.bottom
        u = np.asarray(velocity, dtype=float)
        nb = len(self.count)
        b = np.searchsorted(self.bin_edges, x, side="right") - 1
        inside = (b >= 0) & (b < nb)
        b, u = b[inside], u[inside]
        out = {k: np.zeros_like(getattr(self, k)) for k in self.SUMS}
        out["count"] = np.bincount(b, minlength=nb).astype(float)
        for k in range(3):
            out["u"][:, k] = np.bincount(b, u[:, k], minlength=nb)
            out["u2"][:, k] = np.bincount(b, u[:, k] ** 2, minlength=nb)
        if volume_fraction_at_particles is not None:
            e = np.asarray(volume_fraction_at_particles, dtype=float)[inside]
            out["eps_count"] = np.bincount(b, minlength=nb).astype(float)
            out["eps"] = np.bincount(b, e, minlength=nb)
            out["eps2"] = np.bincount(b, e * e, minlength=nb)
            for k in range(3):
                out["eps_u"][:, k] = np.bincount(b, e * u[:, k], minlength=nb)
        return out

    def add_sums(self, time, sums: dict) -> bool:
        """Accumulate one sample given as its bin sums (bin_sums, added over ranks)."""
        if time < self.start_time:
            return False
        for k in self.SUMS:
            setattr(self, k, getattr(self, k) + sums[k])
        self.samples += 1
        self._convergence.update(self.samples, _safe_divide(self.u[:, 0], self.count))
        return True

    @property
    def convergence(self) -> float:
        return self._convergence.value

    def profiles(self) -> dict:
        c = self.count
        mean_u = _safe_divide(self.u, c[:, None])
        ce = self.eps_count
        return {
            "height": 0.5 * (self.bin_edges[1:] + self.bin_edges[:-1]),
            "samples": self.samples,
            "particle_count": c,
            "particle_velocity_mean": mean_u,
            "particle_velocity_rms": _rms(self.u2, self.u, c[:, None]),
            # <eps_f' u_p'> over the particles (Fig. 8h); NaN without gas fields
            "volume_fraction_particle_velocity_correlation": _safe_divide(self.eps_u, ce[:, None])
            - _safe_divide(self.eps, ce)[:, None] * _safe_divide(self.u, ce[:, None]),
            "convergence": self.convergence,
        }
