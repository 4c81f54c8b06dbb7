"""Operations attached to a simulation and run on a trigger (every N steps).

A hook is any object with an ``every_steps`` attribute (int >= 1) and a ``__call__(sim)``
method; it may also define ``start(sim)`` (called once before the first step of a run) and
``finish(sim)`` (called once at the end of a run). Through ``sim`` a hook sees:

- ``sim.time`` (s), ``sim.step`` (int), ``sim.case`` (the resolved case), ``sim.run_dir``
  (pathlib.Path or None);
- ``sim.particles.position``, ``.velocity`` ((n, 3) arrays, axis 0 vertical), ``.diameter``,
  ``.id`` ((n,) arrays) — read-only views of the core's memory: copy what you keep;
- ``sim.fields``: None without a gas phase, else a mapping with cell-centred arrays
  ``volume_fraction`` (cells), ``velocity`` (cells + (3,)), ``pressure`` (cells), and
  ``sim.grid`` with ``lo``, ``length``, ``cells``, ``spacing``.

Hooks never advance the simulation. Their cost is measured and logged by the simulation.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable


@runtime_checkable
class Hook(Protocol):
    every_steps: int

    def __call__(self, sim) -> None: ...
