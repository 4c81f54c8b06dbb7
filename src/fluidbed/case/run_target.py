"""Where a run should stop, as given to `Simulation.run` or on the command line (--end-time,
--steps): checked before anything is built or written."""

from __future__ import annotations

import math
from numbers import Integral, Real

from .errors import CaseError

STEPS_ALLOWED = "must be a whole number of particle steps >= 0"
END_TIME_ALLOWED = "must be a finite simulated time >= 0 [s]"


def check_run_target(end_time=None, steps=None) -> None:
    if steps is not None and end_time is not None:
        raise CaseError("run", f"steps={steps}, end_time={end_time}", "give steps or end_time, not both")
    if steps is not None and (isinstance(steps, bool) or not isinstance(steps, Integral) or steps < 0):
        raise CaseError("steps", steps, STEPS_ALLOWED)
    if end_time is not None and (isinstance(end_time, bool) or not isinstance(end_time, Real)
                                 or not math.isfinite(end_time) or end_time < 0):
        raise CaseError("end_time", end_time, END_TIME_ALLOWED)
