"""Physical quantities from scene files: SI numbers, or strings of a number and a unit (pint).

``to_si("25 mm", "length")`` is 0.025. Only the dimensions named in ``DIMENSIONS`` are used
in scene files; each maps to its SI unit, which is also the unit of every number in treadsim.
A string is a decimal number followed by a unit made of unit names, ``*``, ``/``, parentheses
and small integer powers (``"1e4 1/m"``, ``"1.4 Pa*s"``, ``"3 m**4"``); nothing in it is
evaluated as an expression, so ``"1/0 m"`` or ``"10**10**10 m"`` are refused, not computed.
"""

import math
import re
from functools import lru_cache

DIMENSIONS = {
    "length": "m",
    "pressure": "Pa",
    "viscosity": "Pa*s",
    "consistency": "Pa*s^n",
    "time": "s",
    "velocity": "m/s",
    "wavenumber": "1/m",
    "spectrum": "m**4",
    "angle": "rad",
    "energy": "J",
    "dimensionless": "",
}

_NUMBER = re.compile(r"\s*([+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)(.*)", re.S)
_UNIT_TOKEN = re.compile(r"\s*(?:([^\W\d_]+)|(\*\*|\^)\s*([+-]?\d{1,2})|(\*|/|\(|\)))")
"""A unit name (letters, e.g. ``um``, ``µm``, ``Pa``), a power ``**2`` / ``^-1``, or one of
``* / ( )``; a unit string is a sequence of these (a space also multiplies)."""


@lru_cache(maxsize=1)
def _registry():
    import pint

    return pint.UnitRegistry()


def _checked_unit(text: str) -> str:
    """``text`` when it is a plain unit expression (see the module docstring), else ValueError.

    A leading ``1/`` (``"1/m"``) is the only number allowed besides powers."""
    rest = re.sub(r"^\s*1\s*/", "/", text)
    depth, pos, after_unit = 0, 0, False
    while pos < len(rest) and rest[pos:].strip():
        m = _UNIT_TOKEN.match(rest, pos)
        if not m or (m.group(2) and not after_unit):  # a power needs a unit or ")" before it
            raise ValueError(f"not a unit: {text.strip()!r} (write a number and a unit, "
                             "e.g. '25 mm'; expressions are not evaluated)")
        after_unit = bool(m.group(1)) or m.group(4) == ")"
        depth += {"(": 1, ")": -1}.get(m.group(4), 0)
        if depth < 0:
            raise ValueError(f"unbalanced parentheses in unit {text.strip()!r}")
        pos = m.end()
    if depth:
        raise ValueError(f"unbalanced parentheses in unit {text.strip()!r}")
    return text.strip()


def to_si(value, dimension: str) -> float:
    """Value in SI units of ``dimension``.

    Args:
        value: an int/float (already SI) or a string such as ``"0.16 MPa"``.
        dimension: a key of ``DIMENSIONS``.

    Raises:
        ValueError: with a short reason, when the string is not a number and a unit, or has
            the wrong unit.
    """
    if isinstance(value, bool):
        raise ValueError("expected a number")
    if isinstance(value, (int, float)):
        return float(value)
    if not isinstance(value, str):
        raise ValueError("expected a number or a string with a unit")
    if dimension == "consistency":
        raise ValueError("give a plain number in Pa s^n (its unit depends on flow_index)")
    unit = DIMENSIONS[dimension]
    m = _NUMBER.fullmatch(value)
    if not m:
        raise ValueError(f"not a number with a unit (e.g. '{_example(dimension)}')")
    number, unit_text = float(m.group(1)), _checked_unit(m.group(2))
    if not math.isfinite(number):
        raise ValueError("must be a finite number")
    if not unit_text:
        if not unit:
            return number
        raise ValueError(f"no unit: give one (e.g. '{_example(dimension)}'), or a plain "
                         f"number in {unit}")
    import pint

    ureg = _registry()
    try:
        parsed = ureg.parse_units(unit_text)
    except (pint.errors.PintError, ValueError, TypeError, AttributeError, SyntaxError):
        raise ValueError(f"unknown unit {unit_text!r}") from None
    try:
        factor = float(ureg.Quantity(1.0, parsed).to(unit or "").magnitude)
    except pint.errors.DimensionalityError:
        raise ValueError(f"wrong unit {unit_text!r}, expected a {dimension} "
                         f"({unit or 'no unit'})") from None
    return number * factor


EXAMPLES = {"length": "25 mm", "pressure": "0.16 MPa", "viscosity": "1.4 Pa*s",
            "consistency": "10", "time": "10 s", "velocity": "1 mm/s",
            "wavenumber": "1e4 1/m", "spectrum": "1e-20 m**4", "energy": "1e-20 J",
            "angle": "60 deg", "dimensionless": "0.5"}
"""An example value of each of ``DIMENSIONS`` (for the messages)."""


def _example(dimension: str) -> str:
    return EXAMPLES[dimension]
