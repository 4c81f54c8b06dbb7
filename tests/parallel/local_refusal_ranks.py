"""Run under mpirun by test_launch.py: `fluidbed run`'s error handling when a check fails on one
rank only (argv[1]: that rank) while the others wait in a collective call of the run. The rank
that refuses must end every rank: mpirun returns, it does not hang."""

import sys

from fluidbed import cli
from fluidbed.case import CaseError
from fluidbed.parallel.ranks import world

refusing = int(sys.argv[1])


def run_that_refuses_on_one_rank(args):
    ranks = world()
    if ranks.rank == refusing:
        raise CaseError("numerics.threads", 99, "refused by this rank's own check")
    ranks.comm.Barrier()  # the others wait here, as in any collective of a run
    return 0


cli.cmd_run = run_that_refuses_on_one_rank
sys.exit(cli.main(["run", "demo-2d"]))
