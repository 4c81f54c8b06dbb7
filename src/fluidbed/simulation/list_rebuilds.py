"""How often the neighbour list is rebuilt, and a warning when it is rebuilt on most steps.

The list holds the pairs within the force range plus a skin (`numerics.neighbor_skin`, in d_p)
and is rebuilt once some particle may have travelled half the skin. A particle that moves c d_p
per step (its CFL_p, Eq. 20) forces a rebuild every step when c exceeds half the skin: in a
bubbling bed a few fast particles do this, and the rebuilds (with the re-sort of the particles)
then cost more than the contacts. The cure is a wider skin: half the skin above c keeps each list
for two steps or more, at the price of longer rows.
"""

import logging
import math

log = logging.getLogger("fluidbed")

# Judged over this many steps at least, so that a start-up burst alone does not warn.
WINDOW_STEPS = 200
# The share of steps with a rebuild above which the warning is given: a list that lasts two
# steps (half of them rebuilt) is what the suggested skin aims for.
MOST_STEPS = 0.75
# The skin suggested: 2.5 times the fastest particle's travel per step, so that half of it
# exceeds that travel with a margin (a list then lasts two steps or more).
TRAVELS_PER_SKIN = 2.5


def suggested_skin(travel_per_step: float, skin: float) -> float:
    """The skin (in d_p) that keeps a list for two steps at the given travel per step (in d_p),
    rounded up to 0.05 and at least 0.05 above the current one."""
    wanted = max(TRAVELS_PER_SKIN * travel_per_step, skin + 0.05)
    return math.ceil(wanted / 0.05 - 1e-9) * 0.05


class RebuildWatch:
    """Counts steps and list builds from the run's start and warns once per run when the list
    was rebuilt on more than three steps in four of the last WINDOW_STEPS or more."""

    def __init__(self, skin: float, builds: int):
        self.skin = skin
        self.steps = 0
        self.builds = 0
        self.travel = 0.0  # the largest CFL_p seen in the window
        self._last_builds = builds
        self.warned = False

    def update(self, steps: int, builds: int, largest_cfl: float, time: float) -> None:
        """After `steps` more steps, with the core's running build count and the chunk's largest
        CFL_p."""
        self.steps += steps
        self.builds += builds - self._last_builds
        self._last_builds = builds
        self.travel = max(self.travel, largest_cfl)
        if self.steps < WINDOW_STEPS:
            return
        if not self.warned and self.builds > MOST_STEPS * self.steps:
            self.warned = True
            log.warning("the neighbour list was rebuilt on %d of the last %d steps (t = %.6g s): the fastest "
                        "particles travel up to %.3g d_p per step (CFL_p), more than half of numerics.neighbor_skin "
                        "= %g d_p, so that each step pays for a rebuild. numerics.neighbor_skin = %.2f would "
                        "keep each list for two steps or more (the physics does not depend on the skin, only the "
                        "order of the sums and so their last bits; a restart may change it)",
                        self.builds, self.steps, time, self.travel, self.skin, suggested_skin(self.travel, self.skin))
        self.steps = self.builds = 0
        self.travel = 0.0
