"""The particle arrays as a user sees them: numpy views of the core's storage (no copies).

Rows are in storage order, which changes when the core re-sorts particles by cell for memory
locality; ``id`` follows a particle across re-sorts.

On several ranks (``mpirun``) each rank sees its own particles, as copies (the core's store
also holds ghost copies of its neighbours' particles and is rebuilt at every list build);
``Simulation.ranks.gather_rows`` collects every rank's rows on rank 0.
"""

from __future__ import annotations

import numpy as np


class ParticleArrays:
    def __init__(self, core):
        self._core = core
        self._decomposed = core.ranks > 1

    def _rows(self, array: np.ndarray) -> np.ndarray:
        return array[self._core.ghost == 0] if self._decomposed else array

    @property
    def count(self) -> int:
        return self._core.owned_count if self._decomposed else self._core.count

    def __len__(self) -> int:
        return self.count

    @property
    def position(self) -> np.ndarray:
        """(n, 3) centres [m]; column 0 is the vertical x. Along a periodic side a centre may lie
        up to half the neighbour skin outside the box between list rebuilds (the core wraps
        positions when it rebuilds); ``Simulation.wrapped_position()`` gives a folded copy."""
        return self._rows(self._core.position)

    @property
    def velocity(self) -> np.ndarray:
        """(n, 3) velocities [m/s]."""
        return self._rows(self._core.velocity)

    @property
    def force(self) -> np.ndarray:
        """(n, 3) contact force of the last evaluation [N] (gravity excluded)."""
        return self._rows(self._core.force)

    @property
    def angular_velocity(self) -> np.ndarray:
        """(n, 3) angular velocities [rad/s]; (0, 3) when the particles do not rotate
        (frictionless contacts)."""
        return self._rows(self._core.angular_velocity) if self._core.frictional else self._core.angular_velocity

    @property
    def radius(self) -> np.ndarray:
        return self._rows(self._core.radius)

    @property
    def diameter(self) -> np.ndarray:
        return 2.0 * self.radius

    @property
    def mass(self) -> np.ndarray:
        return 1.0 / self._rows(self._core.inverse_mass)

    @property
    def id(self) -> np.ndarray:
        return self._rows(self._core.id)

    def sorted_by_id(self, name: str) -> np.ndarray:
        """A copy of an array with rows in id order (stable across re-sorts)."""
        return np.asarray(getattr(self, name))[np.argsort(self.id, kind="stable")]
