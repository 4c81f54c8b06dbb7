"""Running on several processes: the launch (how many ranks started this program) and the
domain decomposition's geometry (cpp/core/decomposition.hpp, bound as fluidbed._core)."""

from .launch import launched_ranks, refuse_several_ranks

__all__ = ["launched_ranks", "refuse_several_ranks"]
