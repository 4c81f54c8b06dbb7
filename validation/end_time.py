"""The simulated time a campaign run goes on to: 1 s of start-up transient (the statistics'
start), then the flow-through times L_x / U_in that the paper needed for converged statistics
(Sec. 4: 25 in 2-D, 8 in 3-D).

    python validation/end_time.py CASE      (a built-in case or a case file; prints seconds)
"""

import sys

from fluidbed.case import Case
from fluidbed.report.paper_metrics import PAPER_FLOW_THROUGHS

TRANSIENT = 1.0


def end_time(case: Case) -> float:
    flow_through = case.domain.length[0] / case.gas.inlet_velocity
    return TRANSIENT + PAPER_FLOW_THROUGHS[case.domain.dimension] * flow_through


if __name__ == "__main__":
    print(f"{end_time(Case.load(sys.argv[1])):.4f}")
