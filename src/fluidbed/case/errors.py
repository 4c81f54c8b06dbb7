"""The one error type for bad input: it names the key, the value and what is allowed."""

from __future__ import annotations


class CaseError(ValueError):
    """A case file, override or argument that cannot be accepted."""

    def __init__(self, key: str, value, allowed: str):
        self.key, self.value, self.allowed = key, value, allowed
        super().__init__(f"{key} = {value!r}: {allowed}")
