"""Grid helpers: trilinear interpolation and periodic images."""

import numpy as np
import pytest

from fluidbed.analysis.grid import Grid, interpolate


def test_interpolation_exact_for_linear_fields_and_periodic():
    g = Grid(lo=[0.0, -0.1, 0.0], length=[0.2, 0.2, 0.1], cells=[10, 8, 4])
    mesh = np.meshgrid(*[g.centres(a) for a in range(3)], indexing="ij")
    field = 1.0 + 2.0 * mesh[0]  # linear in the non-periodic x
    rng = np.random.default_rng(0)
    inner = np.column_stack([rng.uniform(0.01, 0.19, 50), rng.uniform(-0.1, 0.1, 50),
                             rng.uniform(0, 0.1, 50)])
    np.testing.assert_allclose(interpolate(g, field, inner), 1.0 + 2.0 * inner[:, 0], rtol=1e-12)
    # periodic in y: a point and its image one period away agree
    wave = np.cos(2 * np.pi * (mesh[1] + 0.1) / 0.2)[..., None] * np.ones(3)
    shifted = inner + [0.0, 0.2, 0.0]
    np.testing.assert_allclose(interpolate(g, wave, inner), interpolate(g, wave, shifted))
    # held constant within half a cell of a non-periodic boundary
    assert interpolate(g, field, [[0.0, 0.0, 0.05]])[0] == pytest.approx(1.0 + 2.0 * 0.01)


def test_minimum_image_and_dimension():
    g = Grid(lo=[0, 0, 0], length=[1.0, 1.0, 0.01], cells=[10, 10, 1])
    assert g.dimension == 2 and g.active_axes == (0, 1)
    np.testing.assert_allclose(g.minimum_image(np.array([0.9, 0.9, 0.0])), [0.9, -0.1, 0.0])
    np.testing.assert_allclose(g.wrap(np.array([0.5, 1.25, 0.0])), [0.5, 0.25, 0.0])
    with pytest.raises(ValueError, match="axis 0"):
        Grid(lo=[0, 0, 0], length=[1, 1, 1], cells=[2, 2, 2], periodic=(True, True, True))
