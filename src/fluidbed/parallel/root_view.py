"""On-the-fly analyses on several ranks: each call of a hook gathers what it reads onto rank 0
(every rank's particles, in id order, and the whole gas grid) and runs the hook there, as on one
process. The hooks write their files from rank 0. Gathering costs about 60 bytes per particle
and 8 bytes per cell and field on rank 0, one message per rank, at every step that any hook is
due (the hooks due at one step share the gather), which is negligible for the paper's 2-D beds at the default interval and a second or more
per call for Table 3's 34.6 M particles: raise analysis.every_steps there."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

PARTICLE_ARRAYS = ("id", "position", "velocity", "radius")


def root_view(sim) -> SimpleNamespace | None:
    """What a hook reads of sim, gathered on rank 0 (None on the others). Collective. The
    hooks due at one step share one gather (sim._root_view, dropped after them)."""
    cached = getattr(sim, "_root_view", None)
    if cached is not None and cached[0] == sim.step:
        return cached[1]
    view = _gathered_view(sim)
    sim._root_view = (sim.step, view)
    return view


def _gathered_view(sim) -> SimpleNamespace | None:
    own = sim.particles
    rows = sim.ranks.gather_rows({name: np.asarray(getattr(own, name)) for name in PARTICLE_ARRAYS})
    fields = sim._gathered_fields()
    if not sim.ranks.root:
        return None
    particles = SimpleNamespace(**rows, count=len(rows["id"]))
    return SimpleNamespace(time=sim.time, step=sim.step, case=sim.case, grid=sim.grid, run_dir=sim.run_dir,
                           particles=particles, fields=fields, ranks=sim.ranks)


class OnRoot:
    """A hook run on rank 0 with the gathered view; every rank calls it (the gather is
    collective), at the wrapped hook's every_steps."""

    def __init__(self, hook):
        self.hook = hook
        self.every_steps = hook.every_steps

    def start(self, sim) -> None:
        if sim.ranks.root:
            getattr(self.hook, "start", lambda view: None)(_outline(sim))

    def __call__(self, sim) -> None:
        view = root_view(sim)
        if view is not None:
            self.hook(view)

    def finish(self, sim) -> None:
        if sim.ranks.root:
            getattr(self.hook, "finish", lambda view: None)(_outline(sim))


def _outline(sim) -> SimpleNamespace:
    """What a hook's start and finish read (they write, they do not sample): no gather."""
    return SimpleNamespace(run_dir=sim.run_dir, case=sim.case, grid=sim.grid, time=sim.time)
