"""[particles.size_distribution]: the moments the case derives from it, the beds drawn from
it, and the errors of a distribution that makes no sense."""

import math

import numpy as np
import pytest

from fluidbed.case import Case, CaseError
from fluidbed.simulation.initial import initial_particles

BIDISPERSE = ["particles.size_distribution.kind='discrete'", "particles.size_distribution.diameters=[3e-4, 1.5e-4]",
              "particles.size_distribution.fractions=[0.5, 0.5]", "particles.size_distribution.basis='mass'"]


def demo(*overrides, name="demo-2d"):
    return Case.load(name).with_overrides(list(overrides))


def test_single_size_is_the_paper_default():
    case = demo()
    assert case.particles.diameter == 2.1e-4
    assert case.sizes.smallest == case.sizes.largest == 2.1e-4


def test_bidisperse_by_mass_moments():
    case = demo(*BIDISPERSE, "particles.initial.solid_fraction=0.1")
    # equal masses: number ratio small / large = (d_large / d_small)^3 = 8
    assert case.sizes.number_fractions() == pytest.approx([8 / 9, 1 / 9], rel=1e-12)
    n_small, n_large = 8.0, 1.0
    d32 = (n_small * 1.5e-4**3 + n_large * 3e-4**3) / (n_small * 1.5e-4**2 + n_large * 3e-4**2)
    assert case.particles.diameter == pytest.approx(d32, rel=1e-12)
    # the time step and the stiffness resolve the smallest particles (Eqs. 20-21)
    assert case.time.time_step == pytest.approx(case.time.particle_cfl * 1.5e-4 / case.time.velocity_scale)
    m_small = math.pi / 6 * case.particles.density * 1.5e-4**3
    tau = 2 * math.sqrt(0.5 * m_small / case.particles.stiffness)
    assert tau == pytest.approx(case.time.collision_time_ratio * case.time.time_step, rel=1e-12)
    assert case.particles.force_range == pytest.approx(0.05 * 1.5e-4)


def test_bidisperse_lattice_matches_the_mass_fractions():
    case = demo(*BIDISPERSE, "particles.initial.solid_fraction=0.1")
    d = initial_particles(case)["diameter"]
    small = d == 1.5e-4
    assert set(np.unique(d)) == {1.5e-4, 3e-4}
    mass_small = np.sum(d[small] ** 3) / np.sum(d**3)
    # stratified draws: the counts match the number fractions to one particle per class
    assert abs(small.sum() - 8 / 9 * len(d)) <= 1.0
    assert mass_small == pytest.approx(0.5, abs=9 * 1.0 / len(d))
    # the lattice holds the solid fraction asked for: total solid volume / bed region
    s = case.lattice_spacing
    nx, ny, nz = case.lattice_sites
    volume = np.sum(math.pi / 6 * d**3)
    assert volume / (nx * ny * nz * s**3) == pytest.approx(0.1, rel=0.01)


@pytest.mark.parametrize("basis", ["number", "mass"])
def test_lognormal_median_of_its_basis(basis):
    median, sigma = 2e-4, 1.2
    case = demo("particles.size_distribution.kind='lognormal'", f"particles.size_distribution.median={median}",
                f"particles.size_distribution.geometric_std={sigma}", f"particles.size_distribution.basis='{basis}'",
                "particles.initial.kind='random'", "particles.initial.solid_fraction=0.2", name="demo-3d")
    d = initial_particles(case)["diameter"]
    assert d.min() >= median / sigma**3 * (1 - 1e-12) and d.max() <= median * sigma**3 * (1 + 1e-12)
    if basis == "number":
        assert np.median(d) == pytest.approx(median, rel=0.02)
    else:  # the mass median: half the mass in particles below it
        order = np.argsort(d)
        mass = np.cumsum(d[order] ** 3) / np.sum(d**3)
        assert d[order][np.searchsorted(mass, 0.5)] == pytest.approx(median, rel=0.03)
    # Hatch-Choate: a log-normal's Sauter mean is its number median times exp(2.5 ln^2 sigma)
    number_median = median * (1.0 if basis == "number" else math.exp(-3 * math.log(sigma) ** 2))
    hatch_choate = number_median * math.exp(2.5 * math.log(sigma) ** 2)
    assert case.particles.diameter == pytest.approx(hatch_choate, rel=0.01)  # the cut-offs trim 0.3 %


def test_normal_cutoffs_and_mean():
    case = demo("particles.size_distribution.kind='normal'", "particles.size_distribution.mean=2e-4",
                "particles.size_distribution.std=2e-5", "particles.initial.solid_fraction=0.2")
    assert case.particles.size_distribution.min == pytest.approx(1.4e-4)
    assert case.particles.size_distribution.max == pytest.approx(2.6e-4)
    assert case.sizes.moment(1) == pytest.approx(2e-4, rel=1e-6)  # symmetric about its mean


def test_random_packing_has_no_contact_and_stays_inside():
    case = demo(*BIDISPERSE, "particles.initial.kind='random'", "particles.initial.solid_fraction=0.25", name="demo-3d")
    p = initial_particles(case)
    x, d = p["position"], p["diameter"]
    assert len(d) == case.particle_count
    volume = np.sum(math.pi / 6 * d**3)
    L = case.box_length
    assert volume / (case.particles.initial.height * L[1] * L[2]) == pytest.approx(0.25, rel=0.01)
    r = 0.5 * d
    assert np.all(x[:, 0] >= r) and np.all(x[:, 0] <= case.particles.initial.height - r)
    from fluidbed.simulation.pair_search import pairs_within
    pairs, distance = pairs_within(x, d.max() + case.particles.force_range, np.zeros(3), np.array(L), case.periodic)
    assert np.all(distance >= r[pairs[:, 0]] + r[pairs[:, 1]] + case.particles.force_range)


@pytest.mark.parametrize("overrides, key", [
    (["particles.diameter=2.5e-4"], "particles.diameter"),  # not its Sauter mean, 2e-4
    (["particles.size_distribution.fractions=[0.5, 0.4]"], "particles.size_distribution.fractions"),
    (["particles.size_distribution.fractions=[0.5]"], "particles.size_distribution.fractions"),
    (["particles.size_distribution.diameters=[3e-4, -1e-4]"], "particles.size_distribution.diameters"),
    (["particles.size_distribution.basis='volume'"], "particles.size_distribution.basis"),
    ([], "particles.initial.solid_fraction"),  # the lattice at 0.4 cannot hold the largest particle
    (["particles.initial.kind='random'", "particles.initial.solid_fraction=0.35"], "particles.initial.solid_fraction"),
    (["domain.cells=[1200, 1200]", "particles.initial.solid_fraction=0.1"], "domain.cells"),  # cells below d_max
])
def test_bad_distributions_are_refused(overrides, key):
    with pytest.raises(CaseError) as err:
        demo(*BIDISPERSE, *overrides)
    assert err.value.key == key


def test_a_class_of_no_particles_sets_no_size():
    case = demo("particles.size_distribution.kind='discrete'", "particles.size_distribution.diameters=[2e-4, 4e-4]",
                "particles.size_distribution.fractions=[1.0, 0.0]")
    assert case.sizes.smallest == case.sizes.largest == 2e-4
    assert case.particles.diameter == pytest.approx(2e-4)


@pytest.mark.parametrize("overrides, key", [
    (["particles.size_distribution.diameters=[2e-4]"], "particles.size_distribution.diameters"),  # kind single
    (["particles.size_distribution.kind='normal'", "particles.size_distribution.mean=2e-4",
      "particles.size_distribution.std=1e-5", "particles.size_distribution.median=2e-4"],
     "particles.size_distribution.median"),
    (["particles.size_distribution.kind='normal'", "particles.size_distribution.mean=2e-4",
      "particles.size_distribution.std=1e-5", "particles.size_distribution.min=3e-4"],
     "particles.size_distribution.min"),  # beyond the default max, mean + 3 std
])
def test_keys_that_do_not_fit_the_law_are_refused(overrides, key):
    with pytest.raises(CaseError) as err:
        demo(*overrides)
    assert err.value.key == key


def test_bad_continuous_laws_are_refused():
    with pytest.raises(CaseError) as err:
        demo("particles.size_distribution.kind='lognormal'", "particles.size_distribution.median=2e-4",
             "particles.size_distribution.geometric_std=1.0")
    assert err.value.key == "particles.size_distribution.geometric_std"
    with pytest.raises(CaseError) as err:  # mean - 3 std below zero
        demo("particles.size_distribution.kind='normal'", "particles.size_distribution.mean=2e-4",
             "particles.size_distribution.std=1e-4")
    assert err.value.key == "particles.size_distribution.min"
    with pytest.raises(CaseError) as err:
        demo("particles.size_distribution.kind='gamma'")
    assert err.value.key == "particles.size_distribution.kind"
