"""The common input of every source-level model: one ship in one operating condition.

Units (all fields):

* ``speed_kn`` - speed through water (kn), > 0.
* ``length_m`` - length overall (m), > 0; pass ``length_ft`` (ft) instead if you
  have feet (1 ft = 0.3048 m); :attr:`Ship.length_ft` gives it back.
* ``ship_class`` - JOMOPANS-ECHO class id (see ``JE_CLASS_NAMES``); only the
  JOMOPANS-ECHO model uses it.

Optional inputs of the comparison models (``None`` = use :data:`COMPARISON_DEFAULTS`):

* ``displacement_t`` - displacement (t); Ross (1976), Wittekind (2014).
* ``block_coefficient`` - hull block coefficient C_B (-), 0 < C_B <= 1; Wittekind.
* ``cavitation_inception_speed_kn`` - propeller cavitation inception speed CIS (kn); Wittekind.
* ``engine_mass_t`` - mass of one main engine (t); Wittekind.
* ``engine_count`` - number of engines running at the same time (-); Wittekind.
* ``engine_mounting`` - ``"resilient"`` or ``"rigid"``; Wittekind.

The defaults describe a generic ~200 m merchant ship (they are *not* from the
MUTE-DSS paper, which gives only class, length and speed). Models report which
inputs they had to assume (:meth:`Ship.assumed_inputs`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from mute_console.acoustics.source_levels.classes import je_class
from mute_console.errors import MuteError

M_PER_FT = 0.3048
"""Metres per international foot."""

COMPARISON_DEFAULTS: dict[str, float | int | str] = {
    "displacement_t": 40_000.0,
    "block_coefficient": 0.7,
    "cavitation_inception_speed_kn": 10.0,
    "engine_mass_t": 100.0,
    "engine_count": 1,
    "engine_mounting": "resilient",
}
"""Values the comparison models use when a :class:`Ship` field is ``None`` (units as the fields)."""


class Ship(BaseModel):
    """One ship at one speed: the input of every source-level model (units in the field descriptions)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    ship_class: str = Field(description="JOMOPANS-ECHO class id, e.g. 'other', 'container'")
    speed_kn: float = Field(gt=0, description="speed through water (kn)")
    length_m: float = Field(gt=0, description="length overall (m)")
    displacement_t: float | None = Field(None, gt=0, description="displacement (t)")
    block_coefficient: float | None = Field(None, gt=0, le=1, description="block coefficient C_B (-)")
    cavitation_inception_speed_kn: float | None = Field(
        None, gt=0, description="propeller cavitation inception speed (kn)"
    )
    engine_mass_t: float | None = Field(None, gt=0, description="mass of one main engine (t)")
    engine_count: int | None = Field(None, ge=1, description="engines running at the same time (-)")
    engine_mounting: Literal["resilient", "rigid"] | None = Field(None, description="engine mounting")

    @model_validator(mode="before")
    @classmethod
    def _length_from_feet(cls, data: Any) -> Any:
        """Accept ``length_ft`` (ft) in place of ``length_m`` (m)."""
        if isinstance(data, Mapping) and "length_ft" in data:
            values = dict(data)
            length_ft = values.pop("length_ft")
            if values.get("length_m") is not None:
                raise ValueError("length_ft: give length_m or length_ft, not both")
            if not isinstance(length_ft, int | float) or isinstance(length_ft, bool):
                raise ValueError(f"length_ft: must be a number of feet (got {length_ft!r})")
            if not length_ft > 0:
                raise ValueError(f"length_ft: must be greater than 0 ft (got {length_ft!r})")
            values["length_m"] = float(length_ft) * M_PER_FT
            return values
        return data

    @field_validator("ship_class")
    @classmethod
    def _known_class(cls, value: str) -> str:
        """Normalise to a JE class id (aliases like 'research' accepted)."""
        try:
            return je_class(value).name
        except MuteError as exc:
            raise ValueError(str(exc)) from None

    @property
    def length_ft(self) -> float:
        """Length overall (ft)."""
        return self.length_m / M_PER_FT

    @classmethod
    def validated(cls, labels: Mapping[str, str] | None = None, **fields: Any) -> Ship:
        """Build a ship, turning validation errors into a one-line :class:`MuteError`.

        ``labels`` maps field names to the names the user knows them by (e.g. CLI
        flags, ``{"speed_kn": "--speed-kn"}``); the message names the first bad field.
        """
        try:
            return cls(**fields)
        except ValidationError as exc:
            err = exc.errors()[0]
            message = str(err["msg"]).removeprefix("Value error, ")
            if err["loc"]:
                field, shown = str(err["loc"][0]), f" (got {err['input']!r})"
            else:  # raised by a model validator as "field: message (got ...)"
                field, _, message = message.partition(": ")
                shown = ""
            label = (labels or {}).get(field, field)
            raise MuteError(f"invalid {label}: {message}{shown}") from None

    def value(self, name: str) -> Any:
        """Field ``name``, or its :data:`COMPARISON_DEFAULTS` value when the field is ``None``."""
        given = getattr(self, name)
        if given is None:
            return COMPARISON_DEFAULTS[name]
        return given

    def assumed_inputs(self, names: tuple[str, ...]) -> dict[str, Any]:
        """The subset of ``names`` that is ``None`` on this ship, mapped to the default used."""
        return {
            n: COMPARISON_DEFAULTS[n] for n in names if n in COMPARISON_DEFAULTS and getattr(self, n) is None
        }

    def with_speed(self, speed_kn: float) -> Ship:
        """The same ship at another speed (kn)."""
        return type(self)(**{**self.model_dump(), "speed_kn": float(speed_kn)})
