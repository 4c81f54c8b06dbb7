"""The errors a user sees as one line: bad input (CaseError, before any work) and a run that
went wrong (RunFailure, stopped by the core's health check)."""

from .case.errors import CaseError


class RunFailure(RuntimeError):
    """The run went wrong and was stopped; the message is one line for the user."""


__all__ = ["CaseError", "RunFailure"]
