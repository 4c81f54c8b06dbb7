"""Case files: TOML -> validated, typed, resolved case; the paper's cases built in."""

from .builtin import BUILTIN, PRINTED_PARTICLE_COUNT
from .case import Case, apply_overrides
from .errors import CaseError
from .schema import SCHEMA

__all__ = ["BUILTIN", "PRINTED_PARTICLE_COUNT", "Case", "CaseError", "SCHEMA", "apply_overrides"]
