"""Running on several processes: the launch (how many ranks started this program), the ranks
and the decomposition of a case across them (cpp/core/decomposition.hpp, bound as
fluidbed._core)."""

from .launch import launched_ranks
from .ranks import Ranks, check_supported, decomposition_for, near_block, world

__all__ = ["Ranks", "check_supported", "decomposition_for", "launched_ranks", "near_block", "world"]
