"""A validated, resolved case: what a run needs, with every default and derived value filled."""

from __future__ import annotations

import copy
import math
import tomllib
from pathlib import Path
from collections.abc import Mapping
from typing import Iterable

import tomli_w

from .builtin import BUILTIN
from .errors import CaseError
from .resolve import bed_lattice_spacing, box_length, case_sizes, collision_time, grid_cells, particle_mass, resolve
from .size_distribution import SECTION as SIZE_SECTION, SizeDistribution
from .schema import SCHEMA
from .validate import validate_structure


class Section(Mapping):
    """Read-only section whose keys are also attributes (case.particles.diameter)."""

    def __init__(self, values: dict):
        self._values = dict(values)

    def __getitem__(self, name):
        return self._values[name]

    def __iter__(self):
        return iter(self._values)

    def __len__(self):
        return len(self._values)

    def __getattr__(self, name):
        try:
            return self.__dict__["_values"][name]
        except KeyError:
            raise AttributeError(name) from None

    def __repr__(self):
        return f"Section({self._values!r})"


def _nest(sections: dict) -> dict:
    """Back from {section path: values} to nested TOML tables, dropping None."""
    out: dict = {}
    for path, values in sections.items():
        table = out
        for part in [p for p in path.split(".") if p]:
            table = table.setdefault(part, {})
        table.update({k: v for k, v in values.items() if v is not None})
    return out


def _read_case_file(path: Path) -> dict:
    """The TOML tables of a case file; unreadable, non-UTF-8, invalid or empty files are refused."""
    try:
        raw = path.read_bytes()
    except OSError as err:
        raise CaseError("case", str(path), f"cannot be read: {err.strerror}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise CaseError("case", str(path), f"is not UTF-8 text (TOML): byte 0x{raw[err.start]:02x} at offset "
                                           f"{err.start}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise CaseError("case", str(path), f"is not valid TOML: {err}") from None
    if not data:
        # every key has a default, so an empty file would run the defaults: more likely a mistake
        raise CaseError("case", str(path), "holds no keys: start from `fluidbed cases --show demo-2d`")
    return data


def _parse_override(item: str) -> tuple[list[str], object]:
    if "=" not in item:
        raise CaseError("--set", item, "must look like section.key=value")
    path, text = item.split("=", 1)
    try:
        value = tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        value = text
    return path.strip().split("."), value


class Case:
    """A fluidized-bed case. Build with :meth:`load` (file or built-in name) or :meth:`from_dict`."""

    def __init__(self, sections: dict, source: str = "<dict>", given: dict | None = None,
                 base_dir: Path | None = None):
        self._sections = sections
        self.source = source
        # What the user wrote, before defaults and derived values: overrides apply to it, so
        # that a derived value (time step, stiffness, inlet velocity...) follows what it is
        # derived from, as when the overrides are given to load().
        self._given = given if given is not None else _nest(sections)
        self._base_dir = base_dir

    # construction --------------------------------------------------------------------------
    @classmethod
    def from_dict(cls, data: dict, source: str = "<dict>", base_dir: Path | None = None) -> "Case":
        given = copy.deepcopy(data)
        sections = resolve(validate_structure(copy.deepcopy(given)), base_dir)
        return cls(sections, source, given, base_dir)

    @classmethod
    def load(cls, name_or_path: str | Path, overrides: Iterable[str] = ()) -> "Case":
        path = Path(name_or_path)
        if path.is_file():
            data, base, source = _read_case_file(path), path.parent, str(path)
        elif str(name_or_path) in BUILTIN:
            data, base, source = copy.deepcopy(BUILTIN[str(name_or_path)]), None, f"built-in {name_or_path}"
        elif path.is_dir():
            raise CaseError("case", str(path), "is a directory: give a case file (.toml) or a built-in case")
        else:
            raise CaseError("case", str(name_or_path), f"must be a case file or a built-in case: {', '.join(BUILTIN)}")
        return cls.from_dict(apply_overrides(data, overrides), source, base)

    def with_overrides(self, overrides: Iterable[str]) -> "Case":
        """The case as load() would give it with these overrides: values derived from an
        overridden key are derived again."""
        return Case.from_dict(apply_overrides(self._given, overrides), self.source, self._base_dir)

    # access ----------------------------------------------------------------------------------
    def __getattr__(self, name):
        sections = self.__dict__.get("_sections")
        if sections is not None and name in sections and name:
            section = dict(sections[name])
            for sub in sections:
                if sub.startswith(name + "."):
                    section[sub.split(".", 1)[1]] = Section(sections[sub])
            return Section(section)
        raise AttributeError(name)

    @property
    def name(self) -> str:
        return self._sections[""]["name"]

    @property
    def description(self) -> str:
        return self._sections[""]["description"]

    def to_dict(self) -> dict:
        """The resolved case as nested tables; a bed of one size writes no size distribution."""
        sections = dict(self._sections)
        if sections[SIZE_SECTION]["kind"] == "single":
            del sections[SIZE_SECTION]
        return _nest(sections)

    def to_toml(self) -> str:
        header = f"# fluidbed case '{self.name}' (resolved from {self.source}); x is vertical\n"
        return header + tomli_w.dumps(self.to_dict())

    # derived geometry and physics ------------------------------------------------------------
    @property
    def dimension(self) -> int:
        return self._sections["domain"]["dimension"]

    @property
    def box_length(self) -> list[float]:
        """Edge lengths [Lx, Ly, Lz] of the box (2-D: Lz is the layer thickness)."""
        return box_length(self._sections)

    @property
    def cells(self) -> list[int]:
        return grid_cells(self._sections)

    @property
    def periodic(self) -> list[bool]:
        return list(self._sections["domain"]["periodic"])

    @property
    def sizes(self) -> SizeDistribution:
        """The particles' size distribution (one size: particles.diameter)."""
        return case_sizes(self._sections)

    @property
    def lattice_spacing(self) -> float:
        return bed_lattice_spacing(self.sizes, self._sections["particles.initial"]["solid_fraction"])

    @property
    def lattice_sites(self) -> list[int]:
        """Simple-cubic sites per direction: rows up to H0, and as many as fit across."""
        s = self.lattice_spacing
        L = self.box_length
        H0 = self._sections["particles.initial"]["height"]
        return [math.floor(H0 / s + 1e-9)] + [max(1, math.floor(L[i] / s + 1e-9)) for i in (1, 2)]

    @property
    def particle_count(self) -> int | None:
        """Number of particles of the initial lattice or random packing (None for particles from
        a file)."""
        init = self._sections["particles.initial"]
        if init["kind"] == "random":  # the solid fraction of the bed region [0, H0]
            L = self.box_length
            return round(init["solid_fraction"] * init["height"] * L[1] * L[2] / self.sizes.mean_volume)
        if init["kind"] != "lattice":
            return None
        a, b, c = self.lattice_sites
        return a * b * c

    @property
    def particle_mass(self) -> float:
        p = self._sections["particles"]
        return particle_mass(p["diameter"], p["density"])

    @property
    def collision_time(self) -> float:
        """tau_col = 2 sqrt(m_ab / k) of Eq. 21 for two particles of the smallest diameter (the
        nominal one in a bed of one size), the shortest contact."""
        p = self._sections["particles"]
        return collision_time(self.sizes.smallest, p["density"], p["stiffness"])

    def __repr__(self) -> str:
        return f"Case({self.name!r}, from {self.source})"


def apply_overrides(data: dict, overrides: Iterable[str]) -> dict:
    """Apply 'section.key=value' items (values parsed as TOML, else taken as strings)."""
    data = copy.deepcopy(data)
    for item in overrides:
        keys, value = _parse_override(item)
        section, name = ".".join(keys[:-1]), keys[-1]
        if section not in SCHEMA or name not in SCHEMA[section]:
            raise CaseError(".".join(keys), value, "unknown key for --set; see `fluidbed cases --keys`")
        table = data
        for k in keys[:-1]:
            table = table.setdefault(k, {})
        table[name] = value
    return data

