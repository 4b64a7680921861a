"""What-if input as an operator types it: text to numbers, refused in plain words with units.

:func:`read_what_if` reads the ETA (h), speed bounds (kn) and GA budget (s)
as typed, and returns the values or one plain message per problem ("maximum
speed must be more than the minimum, 15 kn; you typed 14 kn"). Nothing is
clamped or rounded: a value is accepted exactly as typed, or refused.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

ETA_RANGE_H: tuple[float, float] = (0.5, 99.0)
"""ETA accepted (h); the scenario checks the voyage is possible at the speed bounds."""
SPEED_RANGE_KN: tuple[float, float] = (0.0, 40.0)
"""Speed bounds accepted (kn)."""
BUDGET_RANGE_S: tuple[float, float] = (1.0, 3600.0)
"""GA time budget accepted (s)."""

FIELD_WORDS: dict[str, tuple[str, str, str]] = {
    "eta_h": ("ETA", "h", "hours"),
    "speed_min_kn": ("minimum speed", "kn", "knots"),
    "speed_max_kn": ("maximum speed", "kn", "knots"),
    "time_budget_s": ("GA budget", "s", "seconds"),
}
"""Field name: (words, unit, unit in words)."""


def fmt(value: float) -> str:
    """A number as an operator typed it (no trailing zeros)."""
    return f"{value:g}"


@dataclass
class WhatIfInput:
    """The values read (None where a field did not read) and the problems, in field order."""

    values: dict[str, float] = field(default_factory=dict)
    problems: dict[str, str] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return not self.problems

    @property
    def message(self) -> str:
        """All problems, one sentence each (empty when fine)."""
        return "; ".join(self.problems.values())


def read_number(name: str, text: str) -> tuple[float | None, str | None]:
    """``text`` of field ``name`` as a finite number, or None and why not (plain words)."""
    words, _unit, unit_words = FIELD_WORDS[name]
    t = str(text).strip().replace(",", ".")
    if not t:
        return None, f"{words} is empty: type a number of {unit_words}"
    try:
        value = float(t)
    except ValueError:
        return None, f"{words} must be a number of {unit_words}; “{text.strip()}” is not a number"
    if not math.isfinite(value):
        return None, f"{words} must be a finite number of {unit_words}"
    return value, None


def _range(name: str, value: float, lo: float, hi: float) -> str | None:
    words, unit, _ = FIELD_WORDS[name]
    if value < lo:
        if lo == 0.0:
            return f"{words} cannot be negative; you typed {fmt(value)} {unit}"
        return f"{words} must be at least {fmt(lo)} {unit}; you typed {fmt(value)} {unit}"
    if value > hi:
        return f"{words} must be at most {fmt(hi)} {unit}; you typed {fmt(value)} {unit}"
    return None


def read_what_if(texts: dict[str, str]) -> WhatIfInput:
    """Read the typed fields (any of :data:`FIELD_WORDS`); see the module doc."""
    out = WhatIfInput()
    for name, text in texts.items():
        if name not in FIELD_WORDS:
            raise KeyError(name)
        value, problem = read_number(name, text)
        if problem is None and value is not None:
            lo, hi = {"eta_h": ETA_RANGE_H, "time_budget_s": BUDGET_RANGE_S}.get(name, SPEED_RANGE_KN)
            problem = _range(name, value, lo, hi)
            if name == "speed_max_kn" and problem is None and value <= 0.0:
                problem = f"maximum speed must be more than 0 kn; you typed {fmt(value)} kn"
        if problem is not None:
            out.problems[name] = problem
        elif value is not None:
            out.values[name] = value
    lo_kn, hi_kn = out.values.get("speed_min_kn"), out.values.get("speed_max_kn")
    if lo_kn is not None and hi_kn is not None and hi_kn <= lo_kn:
        out.problems["speed_max_kn"] = (
            f"maximum speed must be more than the minimum, {fmt(lo_kn)} kn; you typed {fmt(hi_kn)} kn"
        )
        del out.values["speed_max_kn"]
    return out


SPEED_ORDER_WORDS: dict[str, tuple[str, str, float, float]] = {
    "max_change_kn_per_10min": ("fastest speed change", "kn per 10 min", 0.01, 100.0),
    "min_interval_min": ("minimum time between speed orders", "min", 0.0, 1440.0),
    "max_orders": ("maximum number of speed orders", "orders", 0.0, 1000.0),
}
"""Speed-order field: (words, unit, lowest, highest); an empty field means no limit."""


def read_speed_orders(texts: dict[str, str]) -> tuple[dict[str, float | int | None], list[str]]:
    """The typed speed-order limits as the scenario's ``speed_orders`` fields, and the problems.

    The rate is typed per 10 min (as a bridge says it) and stored per minute; an empty field
    means no limit; the number of orders must be a whole number. Nothing is clamped.
    """
    values: dict[str, float | int | None] = {
        "max_change_kn_per_min": None,
        "min_interval_min": 0.0,
        "max_orders": None,
    }
    problems: list[str] = []
    for name, text in texts.items():
        words, unit, lo, hi = SPEED_ORDER_WORDS[name]
        t = str(text).strip().replace(",", ".")
        if not t:
            continue
        try:
            value = float(t)
        except ValueError:
            problems.append(
                f"{words} must be a number of {unit}, or empty for no limit; “{t}” is not a number"
            )
            continue
        if not math.isfinite(value) or value < lo or value > hi:
            problems.append(f"{words} must be between {fmt(lo)} and {fmt(hi)} {unit}; you typed {fmt(value)}")
            continue
        if name == "max_orders":
            if value != int(value):
                problems.append(f"{words} must be a whole number; you typed {fmt(value)}")
                continue
            values["max_orders"] = int(value)
        elif name == "max_change_kn_per_10min":
            values["max_change_kn_per_min"] = value / 10.0
        else:
            values["min_interval_min"] = value
    return values, problems
