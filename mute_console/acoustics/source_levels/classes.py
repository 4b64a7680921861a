"""The 13 JOMOPANS-ECHO ship classes and their coefficients, by class id.

Source: MacGillivray & de Jong (2021), J. Mar. Sci. Eng. 9:369. A leaf module:
a :class:`~mute_console.acoustics.source_levels.ship.Ship` validates its
``ship_class`` here, and the JOMOPANS-ECHO model
(:mod:`~mute_console.acoustics.source_levels.jomopans_echo`) reads the coefficients.
"""

from __future__ import annotations

from dataclasses import dataclass

from mute_console.errors import MuteError

D_DEFAULT = 3.0
"""Spectral shape parameter D of the main spectrum (-), all classes but cruise."""
F1_HZ_KN = 480.0
"""f1 = F1_HZ_KN / v_c (Hz, v_c in kn)."""
F1_LF_HZ_KN = 600.0
"""f1_LF = F1_LF_HZ_KN / v_c (Hz, v_c in kn)."""


@dataclass(frozen=True)
class JEClass:
    """One JOMOPANS-ECHO ship class and its coefficients."""

    name: str
    """Class id used throughout MUTE (lower case)."""
    title: str
    reference_speed_kn: float
    """Class reference speed v_c (kn)."""
    d: float = D_DEFAULT
    """D of the main spectrum (-)."""
    d_lf: float | None = None
    """D_LF of the low-frequency cargo spectrum (-); ``None`` for non-cargo classes."""

    @property
    def is_cargo(self) -> bool:
        """True for the classes with the extra low-frequency spectrum below 100 Hz."""
        return self.d_lf is not None

    @property
    def f1_hz(self) -> float:
        """Corner frequency f1 = 480 / v_c of the main spectrum (Hz)."""
        return F1_HZ_KN / self.reference_speed_kn

    @property
    def f1_lf_hz(self) -> float:
        """Corner frequency f1_LF = 600 / v_c of the cargo low-frequency spectrum (Hz)."""
        return F1_LF_HZ_KN / self.reference_speed_kn


_CLASSES: tuple[JEClass, ...] = (
    JEClass("fishing", "Fishing", 6.4),
    JEClass("tug", "Tug", 3.7),
    JEClass("naval", "Naval", 11.1),
    JEClass("recreational", "Recreational", 10.6),
    JEClass("government", "Government/research", 8.0),
    JEClass("cruise", "Cruise", 17.1, d=4.0),
    JEClass("passenger", "Passenger", 9.7),
    JEClass("bulker", "Bulker", 13.9, d_lf=0.8),
    JEClass("container", "Container ship", 18.0, d_lf=0.8),
    JEClass("vehicle_carrier", "Vehicle carrier", 15.8, d_lf=1.0),
    JEClass("tanker", "Tanker", 12.4, d_lf=1.0),
    JEClass("other", "Other", 7.4),
    JEClass("dredger", "Dredger", 9.5),
)

JE_CLASSES: dict[str, JEClass] = {c.name: c for c in _CLASSES}
"""The 13 JE classes by id."""
JE_CLASS_NAMES: tuple[str, ...] = tuple(JE_CLASSES)
"""Valid class ids, in the order of the JE paper."""

_ALIASES: dict[str, str] = {
    "research": "government",
    "government_research": "government",
    "containership": "container",
    "container_ship": "container",
    "vehicle": "vehicle_carrier",
    "vehicle_carrier_ship": "vehicle_carrier",
    "car_carrier": "vehicle_carrier",
    "bulk": "bulker",
    "bulk_carrier": "bulker",
}


def je_class(name: str) -> JEClass:
    """The JE class for ``name`` (case, '-', '/' and spaces ignored); MuteError if unknown."""
    key = str(name).strip().lower().replace("-", "_").replace(" ", "_").replace("/", "_")
    key = _ALIASES.get(key, key)
    try:
        return JE_CLASSES[key]
    except KeyError:
        raise MuteError(f"unknown ship class {name!r}; choose one of {', '.join(JE_CLASS_NAMES)}") from None
