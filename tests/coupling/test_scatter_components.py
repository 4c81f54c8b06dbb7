"""The five-component scatter of the coupled step equals one- and three-component scatters."""

import numpy as np
import pytest

from fluidbed import _core


@pytest.mark.parametrize("cells, length", [([20, 10, 1], [0.02, 0.01, 0.0005]), ([12, 8, 8], [0.012, 0.008, 0.008])])
def test_scatter5_matches_scatter_and_scatter3(cells, length):
    m = _core.Mollifier(cells, [0, 0, 0], length, [False, True, True], 0.001)
    rng = np.random.default_rng(3)
    n = 6000
    position = rng.uniform(0, 1, (n, 3)) * np.array(length)
    q = rng.normal(size=(n, 5))
    five = m.scatter5(position, q)
    assert np.array_equal(five[..., 0], m.scatter(position, q[:, 0]))
    assert np.array_equal(five[..., 1], m.scatter(position, q[:, 1]))
    assert np.array_equal(five[..., 2:], m.scatter3(position, q[:, 2:]))
    cell_volume = np.prod(np.array(length) / np.array(cells))
    assert np.allclose(five.sum(axis=(0, 1, 2)) * cell_volume, q.sum(axis=0), rtol=1e-12, atol=1e-12 * np.abs(q).sum())
