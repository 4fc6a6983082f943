"""Parameters described once: unit, meaning and admissible range on the dataclass fields.

Every field of a parameter dataclass (:class:`~roughnav.cost.costmap.CostParams`,
:class:`~roughnav.sensing.visibility.SensorParams`, ...) is declared with
:func:`param`, which returns a :func:`dataclasses.field` carrying a
:class:`ParamInfo` in its metadata. The problem-file key tables
(:data:`roughnav.io.problem.TABLES`), the checks of the problem loader and the
key tables of ``docs/problem-format.md`` are generated from it, so a new
parameter is one field line.

Conventions
-----------
* ``unit`` is the unit of the field in the library (metres, radians, ...).
* The problem-file key is the field name with the suffix of its unit
  (``_m``, ``_deg`` for radians, ``_m_per_m``, ``_per_m``, ``_m_per_rad``,
  ``_s``; none for a pure number) unless ``key`` says otherwise. An angle
  field (unit ``"rad"``) is written in degrees in the file.
* The bounds ``gt``, ``ge``, ``lt``, ``le`` are in the unit of the
  problem-file key (degrees for an angle), and are what the problem loader
  checks; the dataclass's own ``__post_init__`` checks stay where they are
  (consistency between fields, for instance).

Examples
--------
>>> import dataclasses
>>> @dataclasses.dataclass(frozen=True)
... class P:
...     r: float = param(0.8, unit="m", doc="disc radius", gt=0)
>>> info(dataclasses.fields(P)[0]).key
'r_m'
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

__all__ = ["FILE_UNITS", "ParamInfo", "info", "param", "part"]

#: Library unit -> (suffix of the problem-file key, unit of the file value, file value x scale = library value).
FILE_UNITS: dict[str, tuple[str, str, float]] = {
    "m": ("_m", "m", 1.0),
    "rad": ("_deg", "deg", math.pi / 180.0),
    "m/m": ("_m_per_m", "m/m", 1.0),
    "1/m": ("_per_m", "1/m", 1.0),
    "m/rad": ("_m_per_rad", "m/rad", 1.0),
    "s": ("_s", "s", 1.0),
    "": ("", "", 1.0),
}

_METADATA_KEY = "roughnav"


@dataclass(frozen=True)
class ParamInfo:
    """What a parameter is: unit, meaning, problem-file key and admissible range.

    Attributes
    ----------
    unit : str
        Unit of the field in the library (``"m"``, ``"rad"``, ``""``...).
    doc : str
        One-line meaning.
    key : str
        Problem-file key (empty: the field is not read from problem files).
    kind : str
        ``"float"``, ``"int"``, ``"bool"``, ``"str"`` or ``"floats"`` (a list
        of numbers); ``""``: from the default's type.
    gt, ge, lt, le : float or None
        Bounds of the value in the key's unit (degrees for an angle).
    choices : tuple of str
        Admissible strings (empty: any).
    expected : str
        The "expected ..." text of a failed range check when not the default
        one (e.g. ``"an integer >= 4"``).
    parts : tuple of ParamInfo
        For a tuple field written as one key per element: the keys of the
        elements, in order.
    """

    unit: str
    doc: str
    key: str = ""
    kind: str = ""
    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    choices: tuple[str, ...] = ()
    expected: str = ""
    parts: tuple[ParamInfo, ...] = ()

    @property
    def file_unit(self) -> str:
        """Unit of the value as written in a problem file (``"deg"`` for an angle)."""
        return FILE_UNITS[self.unit][1] if self.unit in FILE_UNITS else self.unit

    @property
    def scale(self) -> float:
        """Library value = file value x scale (π/180 for an angle)."""
        return FILE_UNITS[self.unit][2] if self.unit in FILE_UNITS else 1.0

    def admits(self, x: float) -> bool:
        """Whether a finite value ``x`` (in the key's unit) lies within the bounds."""
        return not (
            (self.gt is not None and not x > self.gt)
            or (self.ge is not None and not x >= self.ge)
            or (self.lt is not None and not x < self.lt)
            or (self.le is not None and not x <= self.le)
        )

    def range_text(self) -> str:
        """The bounds as written in the documentation: ``"> 0"``, ``"(0, 90]"``, ``"any finite"``."""
        lo, lo_open = (self.gt, True) if self.gt is not None else (self.ge, False)
        hi, hi_open = (self.lt, True) if self.lt is not None else (self.le, False)
        if lo is not None and hi is not None:
            return f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"
        if lo is not None:
            return f"{'>' if lo_open else '>='} {lo:g}"
        if hi is not None:
            return f"{'<' if hi_open else '<='} {hi:g}"
        return "any finite"

    def expected_text(self) -> str:
        """What a value out of range is told it should be (the problem loader's message)."""
        if self.expected:
            return self.expected
        unit = self.file_unit
        text = " degrees" if unit == "deg" else (f" {unit}" if unit else "")
        rng = self.range_text()
        if rng[0] in "([":
            return f"an angle in {rng}{text}" if unit == "deg" else f"a number in {rng}{text}"
        return f"a number {rng}{text}"


def _key(name: str, unit: str, key: str | None) -> str:
    if key is not None:
        return key
    return name + FILE_UNITS[unit][0] if unit in FILE_UNITS else name


def part(
    key: str,
    *,
    unit: str,
    doc: str,
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
) -> ParamInfo:
    """The problem-file key of one element of a tuple parameter (see ``parts`` of :func:`param`).

    Parameters
    ----------
    key : str
        Problem-file key of the element.
    unit : str
        Library unit of the element (``"m"``, ``"rad"``...).
    doc : str
        One-line meaning.
    gt, ge, lt, le : float, optional
        Bounds in the key's unit (degrees for an angle).

    Returns
    -------
    ParamInfo
    """
    return ParamInfo(unit, doc, key, "float", gt, ge, lt, le)


def param(
    default: Any = dataclasses.MISSING,
    *,
    unit: str,
    doc: str,
    key: str | None = None,
    kind: str = "",
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
    choices: tuple[str, ...] = (),
    expected: str = "",
    parts: tuple[ParamInfo, ...] = (),
    toml: bool = True,
) -> Any:
    """A dataclass field with its unit, meaning and admissible range in the metadata.

    Parameters
    ----------
    default : object
        The default value (in the library unit, e.g. radians).
    unit : str
        Library unit of the field: ``"m"``, ``"rad"``, ``"m/m"``, ``"1/m"``,
        ``"m/rad"``, ``"s"``, ``""`` (a pure number), or any other text.
    doc : str
        One-line meaning (shown in ``docs/problem-format.md``).
    key : str, optional
        Problem-file key; default: the field name with the unit's suffix.
    kind : str, optional
        ``"float"``, ``"int"``, ``"bool"``, ``"str"`` or ``"floats"``;
        default: from the type of ``default`` (needed when it is None).
    gt, ge, lt, le : float, optional
        Bounds (strictly greater, greater or equal, ...) in the key's unit
        (degrees for an angle), checked on reading a problem file.
    choices : tuple of str
        Admissible strings.
    expected : str
        Text of a failed range check, when not the generated one.
    parts : tuple of ParamInfo
        For a tuple field: one :func:`part` per element, each its own key.
    toml : bool
        False: the field is not read from problem files.

    Returns
    -------
    dataclasses.Field
        ``field(default=default, metadata={"roughnav": ParamInfo(...)})``;
        the key is filled in by :func:`info`.
    """
    meta = ParamInfo(unit, doc, "" if not toml else (key or ""), kind, gt, ge, lt, le, choices, expected, parts)
    return dataclasses.field(default=default, metadata={_METADATA_KEY: (meta, toml)})


def info(f: dataclasses.Field[Any]) -> ParamInfo | None:
    """The :class:`ParamInfo` of a dataclass field (None for a field not declared with :func:`param`).

    Parameters
    ----------
    f : dataclasses.Field
        A field of a parameter dataclass.

    Returns
    -------
    ParamInfo or None
        With ``key`` (the problem-file key; empty when not read from files)
        and ``kind`` filled in.
    """
    entry = f.metadata.get(_METADATA_KEY)
    if entry is None:
        return None
    meta, toml = entry
    kind = meta.kind
    if not kind:
        d = f.default
        kind = "bool" if isinstance(d, bool) else "int" if isinstance(d, int) else "float"
        kind = "str" if isinstance(d, str) else kind
    key = _key(f.name, meta.unit, meta.key or None) if toml and not meta.parts else meta.key
    return dataclasses.replace(meta, key=key, kind=kind)
