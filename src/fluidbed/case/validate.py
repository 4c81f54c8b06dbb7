"""Check a raw case mapping against the schema: unknown keys, types, shapes.

Physical constraints between keys (a bed higher than the box, cells smaller than a particle)
are checked after derived values are filled in, in :mod:`fluidbed.case.resolve`.
"""

from __future__ import annotations

import math
from typing import Any

from .errors import CaseError
from .schema import SCHEMA, Key

_SCALAR_KINDS = {"float", "int", "bool", "str"}


def _is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def check_value(path: str, key: Key, value: Any) -> Any:
    """Return the value converted to the key's type, or raise CaseError."""
    if value is None:
        return None
    kind = key.kind
    if kind == "list":
        if not isinstance(value, (list, tuple)):
            raise CaseError(path, value, "must be a list of numbers")
        element = Key("float", None, key.doc)
        return [check_value(f"{path}[{i}]", element, v) for i, v in enumerate(value)]
    if kind in ("floats", "ints", "bools"):
        if not isinstance(value, (list, tuple)) or not 1 <= len(value) <= 3:
            raise CaseError(path, value, f"must be a list of 2 or 3 {kind[:-1]} values")
        element = Key(kind[:-1], None, key.doc)
        return [check_value(f"{path}[{i}]", element, v) for i, v in enumerate(value)]
    if kind == "float":
        if not _is_number(value) or not math.isfinite(value):
            raise CaseError(path, value, "must be a finite number")
        return float(value)
    if kind == "int":
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        if not isinstance(value, int) or isinstance(value, bool):
            raise CaseError(path, value, "must be an integer")
        return value
    if kind == "bool":
        if not isinstance(value, bool):
            raise CaseError(path, value, "must be true or false")
        return value
    if kind == "str":
        if not isinstance(value, str):
            raise CaseError(path, value, "must be a string")
        return value
    raise AssertionError(kind)


def _flatten(data: dict, prefix: str = "") -> dict[str, dict]:
    """Split nested TOML tables into {section path: {key: value}}."""
    sections: dict[str, dict] = {prefix: {}}
    for name, value in data.items():
        path = f"{prefix}.{name}" if prefix else name
        if isinstance(value, dict) and path in SCHEMA:
            sections.update(_flatten(value, path))
        elif isinstance(value, dict):
            raise CaseError(path, "{...}", f"unknown section; allowed: {', '.join(s for s in SCHEMA if s)}")
        else:
            sections[prefix][name] = value
    return sections


def validate_structure(data: dict) -> dict[str, dict[str, Any]]:
    """Typed values for every schema key (defaults where absent); unknown keys are errors."""
    given = _flatten(data)
    result: dict[str, dict[str, Any]] = {}
    for section, keys in SCHEMA.items():
        values = given.get(section, {})
        for name in values:
            if name not in keys:
                path = f"{section}.{name}" if section else name
                raise CaseError(path, values[name], f"unknown key; allowed in [{section or 'top level'}]: {', '.join(keys)}")
        result[section] = {}
        for name, key in keys.items():
            path = f"{section}.{name}" if section else name
            raw = values.get(name, key.default)
            result[section][name] = check_value(path, key, raw)
    return result
