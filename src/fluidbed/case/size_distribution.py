"""Particle size distributions: ``[particles.size_distribution]``.

A distribution is given by number or by mass (``basis``) as a discrete list of diameters with
fractions, or as a normal or log-normal law between cut-offs. What the rest of the case needs
from it are its moments: the smallest and largest diameters (time step, stiffness, cell size,
lattice spacing), the Sauter mean d_32 = <d^3> / <d^2> (the nominal diameter: U_mf, skin) and
the mean particle volume (the lattice's solid fraction). Diameters are drawn by the inverse of
the number distribution's cumulative function.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import CaseError
from .schema import SCHEMA

SECTION = "particles.size_distribution"
KINDS = ("single", "discrete", "normal", "lognormal")
# Nodes of the numerical cumulative function of a continuous law: its quantiles and moments are
# then exact to about 1e-7 relative (trapezoids on a smooth density).
CONTINUOUS_NODES = 4097
# Cut-offs a continuous law takes when none is given: 3 standard deviations (normal) or a factor
# geometric_std^3 (log-normal) either side, 99.7 % of it.
DEFAULT_CUTOFF_WIDTHS = 3.0


@dataclass(frozen=True)
class SizeDistribution:
    """The number distribution of diameters: nodes d with cumulative fractions (discrete:
    one step per diameter; continuous: piecewise linear on CONTINUOUS_NODES)."""

    diameters: np.ndarray  # ascending
    cumulative: np.ndarray  # number fraction at or below each diameter, last = 1
    discrete: bool

    @property
    def smallest(self) -> float:
        return float(self.diameters[0])

    @property
    def largest(self) -> float:
        return float(self.diameters[-1])

    def moment(self, k: int) -> float:
        """<d^k> over the number distribution."""
        if self.discrete:
            fraction = np.diff(self.cumulative, prepend=0.0)
            return float(np.sum(fraction * self.diameters**k))
        # the cumulative function is linear between nodes: d^k averaged over each interval
        lo, hi = self.diameters[:-1], self.diameters[1:]
        mean_power = (hi ** (k + 1) - lo ** (k + 1)) / ((k + 1) * (hi - lo))
        return float(np.sum(np.diff(self.cumulative) * mean_power))

    @property
    def sauter_mean(self) -> float:
        return self.moment(3) / self.moment(2)

    @property
    def mean_volume(self) -> float:
        return math.pi / 6.0 * self.moment(3)

    def quantile(self, u: np.ndarray) -> np.ndarray:
        """Diameters at number fractions u in [0, 1) (u uniform gives a sample of the law)."""
        u = np.asarray(u, dtype=float)
        if self.discrete:
            index = np.searchsorted(self.cumulative, u, side="right")
            return self.diameters[np.minimum(index, len(self.diameters) - 1)]
        return np.interp(u, self.cumulative, self.diameters)

    def number_fractions(self) -> np.ndarray:
        """Discrete: each diameter's number fraction."""
        return np.diff(self.cumulative, prepend=0.0)


def _require(ok: bool, key: str, value, allowed: str) -> None:
    if not ok:
        raise CaseError(f"{SECTION}.{key}", value, allowed)


def _discrete(section: dict) -> SizeDistribution:
    d = np.asarray(section["diameters"], dtype=float)
    f = np.asarray(section["fractions"], dtype=float)
    _require(len(d) >= 1, "diameters", section["diameters"], "must list at least one diameter [m] (kind = 'discrete')")
    _require(bool(np.all(d > 0)), "diameters", section["diameters"], "must all be > 0 [m]")
    _require(len(np.unique(d)) == len(d), "diameters", section["diameters"], "must not list a diameter twice")
    _require(len(f) == len(d), "fractions", section["fractions"],
             f"must give one fraction per diameter ({len(d)} diameters)")
    _require(bool(np.all(f >= 0)) and f.sum() > 0, "fractions", section["fractions"], "must be >= 0 with a positive sum")
    _require(abs(f.sum() - 1.0) <= 1e-6, "fractions", section["fractions"],
             f"must sum to 1 (they sum to {f.sum():.8g})")
    number = f / d**3 if section["basis"] == "mass" else f
    present = number > 0  # a class of fraction 0 holds no particle, nor sets the smallest or largest
    d, number = d[present], number[present]
    order = np.argsort(d)
    cumulative = np.cumsum(number[order]) / number.sum()
    cumulative[-1] = 1.0
    return SizeDistribution(d[order], cumulative, discrete=True)


def _cutoffs(section: dict, lo: float, hi: float) -> tuple[float, float]:
    low = section["min"] if section["min"] is not None else lo
    high = section["max"] if section["max"] is not None else hi
    _require(low > 0, "min", low, "must be > 0 [m] (a normal law with its default cut-off mean - 3 std "
             "reaches zero: give min)")
    if section["max"] is None:  # the given min is what lies beyond the default max
        _require(high > low, "min", low, f"must be < max = {high:.6g} m (the default cut-off; or give max)")
    _require(high > low, "max", high, f"must be > min = {low:.6g} m")
    return low, high


def _continuous(section: dict) -> SizeDistribution:
    kind = section["kind"]
    if kind == "normal":
        mean, std = section["mean"], section["std"]
        _require(mean is not None and mean > 0, "mean", mean, "must be given, > 0 [m] (kind = 'normal')")
        _require(std is not None and std > 0, "std", std, "must be given, > 0 [m] (kind = 'normal')")
        w = DEFAULT_CUTOFF_WIDTHS * std
        low, high = _cutoffs(section, mean - w, mean + w)
        d = np.linspace(low, high, CONTINUOUS_NODES)
        density = np.exp(-0.5 * ((d - mean) / std) ** 2)
    else:
        median, sigma = section["median"], section["geometric_std"]
        _require(median is not None and median > 0, "median", median, "must be given, > 0 [m] (kind = 'lognormal')")
        _require(sigma is not None and sigma > 1, "geometric_std", sigma,
                 "must be given, > 1 (kind = 'lognormal'; 1 would be a single size)")
        w = sigma**DEFAULT_CUTOFF_WIDTHS
        low, high = _cutoffs(section, median / w, median * w)
        d = np.geomspace(low, high, CONTINUOUS_NODES)
        density = np.exp(-0.5 * (np.log(d / median) / math.log(sigma)) ** 2) / d
    if section["basis"] == "mass":  # a mass density over d: the number density is it over d^3
        density = density / d**3
    cumulative = np.concatenate([[0.0], np.cumsum(0.5 * (density[1:] + density[:-1]) * np.diff(d))])
    _require(cumulative[-1] > 0, "min", low, "and max leave no probability between them")
    return SizeDistribution(d, cumulative / cumulative[-1], discrete=False)


# The keys each kind reads; any other key of the section given with it is refused.
KIND_KEYS = {"single": (), "discrete": ("diameters", "fractions", "basis"),
             "normal": ("mean", "std", "min", "max", "basis"),
             "lognormal": ("median", "geometric_std", "min", "max", "basis")}
UNSET = {key: SCHEMA[SECTION][key].default for key in
         ("diameters", "fractions", "basis", "mean", "std", "median", "geometric_std", "min", "max")}


def size_distribution(section: dict, diameter: float) -> SizeDistribution:
    """The section's number distribution; kind = 'single' is every particle of `diameter`."""
    kind = section["kind"]
    _require(kind in KINDS, "kind", kind, "must be 'single', 'discrete', 'normal' or 'lognormal'")
    _require(section["basis"] in ("number", "mass"), "basis", section["basis"], "must be 'number' or 'mass'")
    for key, unset in UNSET.items():
        _require(key in KIND_KEYS[kind] or section[key] == unset, key, section[key],
                 f"is not read with kind = '{kind}' (it takes {', '.join(KIND_KEYS[kind]) or 'no other key'})")
    if kind == "single":
        return SizeDistribution(np.array([diameter]), np.array([1.0]), discrete=True)
    if kind == "discrete":
        return _discrete(section)
    return _continuous(section)


def draw_diameters(sizes: SizeDistribution, count: int, rng: np.random.Generator) -> np.ndarray:
    """`count` diameters of the law, stratified: one draw in each of `count` equal slices of the
    number fractions, in random order, so that a bed's fractions match the law to one particle
    per class (independent draws would leave a 1/sqrt(count) error)."""
    if count == 0:
        return np.empty(0)
    u = (rng.permutation(count) + rng.uniform(0.0, 1.0, count)) / count
    return sizes.quantile(u)
