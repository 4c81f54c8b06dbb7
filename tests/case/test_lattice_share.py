"""A rank builds only its share of the initial lattice (chunk by chunk), and the shares of all
ranks together are the whole lattice: the same sites, ids and jitter."""

import numpy as np

from fluidbed import Case, _core
from fluidbed.simulation import initial


def test_the_ranks_shares_make_up_the_whole_lattice(monkeypatch):
    case = Case.load("demo-3d")
    whole = initial.lattice_particles(case)
    monkeypatch.setattr(initial, "LATTICE_CHUNK", 1000)  # several chunks, cut mid-layer
    dec = _core.Decomposition(case.cells, [1, 2, 2], case.periodic)
    shares = []
    for rank in range(4):
        def keep(position, rank=rank):
            return _core.particle_owners(dec, [0, 0, 0], case.box_length, case.periodic, position) == rank
        shares.append(initial.lattice_particles(case, keep))
    ids = np.concatenate([s["id"] for s in shares])
    assert all(len(s["id"]) > 0 for s in shares)
    np.testing.assert_array_equal(np.sort(ids), np.arange(len(whole["position"])))
    position = np.concatenate([s["position"] for s in shares])
    np.testing.assert_array_equal(position[np.argsort(ids)], whole["position"])
