"""Ship source-level models, selectable by name.

The planner's model is JOMOPANS-ECHO (``"jomopans-echo"``, MacGillivray & de Jong
2021); Ross (1976), Wittekind (2014) and RANDI 3.1 are there for comparison.
Every model takes a :class:`Ship` (speed in kn, length in m or ft, plus the
optional inputs the comparison models need) and returns spectral density levels
in dB re 1 uPa^2 m^2/Hz; :meth:`SourceLevelModel.spectrum` adds decidecade band
levels and the broadband level in dB re 1 uPa m.

>>> ship = Ship(ship_class="other", speed_kn=12.7, length_ft=684.97)
>>> round(get_model("jomopans-echo").spectrum(ship).broadband_db, 2)
191.97

:data:`MODELS` is a :class:`~mute_console.registry.Registry`: :func:`get_model`
builds a new (stateless) model object per call. The speed-separable models
(JOMOPANS-ECHO, Ross; :mod:`.separable`) also give a ship's band levels at any
array of speeds, which is what planning, the simulator and the maps use:

>>> levels = ship_source_levels("other", 684.97 * M_PER_FT)
>>> round(float(levels.broadband_db(12.7)), 2)
191.97
"""

from __future__ import annotations

from mute_console.acoustics.bands import STANDARD_BANDS, BandSet
from mute_console.acoustics.source_levels import jomopans_echo
from mute_console.acoustics.source_levels.ais_classes import (
    CONTAINER_MIN_SPEED_KN,
    CRUISE_MIN_LENGTH_M,
    ais_type_table,
    je_class_for_ais_type,
)
from mute_console.acoustics.source_levels.base import SourceLevelModel, SourceSpectrum
from mute_console.acoustics.source_levels.classes import JE_CLASS_NAMES, JE_CLASSES, JEClass, je_class
from mute_console.acoustics.source_levels.jomopans_echo import JomopansEchoModel
from mute_console.acoustics.source_levels.randi import RandiModel
from mute_console.acoustics.source_levels.ross import RossModel
from mute_console.acoustics.source_levels.separable import ShipSourceLevels, SpeedSeparableModel
from mute_console.acoustics.source_levels.ship import COMPARISON_DEFAULTS, M_PER_FT, Ship
from mute_console.acoustics.source_levels.wittekind import WittekindModel
from mute_console.errors import MuteError
from mute_console.registry import Registry


def _model_key(name: str) -> str:
    return name.strip().lower().replace("_", "-")


MODELS: Registry[SourceLevelModel] = Registry("source-level model", normalise=_model_key)
"""The source-level models by name (case-insensitive, '_' = '-'); JOMOPANS-ECHO first."""
for _model in (JomopansEchoModel, RossModel, WittekindModel, RandiModel):
    MODELS.register(_model.name, _model)
DEFAULT_MODEL = JomopansEchoModel.name

_ANY_SPEED_KN = 1.0
"""The speed a :class:`Ship` is built with where only its speed-independent levels are read (kn)."""


def get_model(name: str) -> SourceLevelModel:
    """A new model object of the model registered as ``name``; a one-line MuteError if unknown."""
    return MODELS.get(name)


def separable_models() -> tuple[str, ...]:
    """Names of the speed-separable models (the ones planning can use)."""
    return tuple(n for n in MODELS.names() if isinstance(MODELS.get(n), SpeedSeparableModel))


def source_levels_of(
    ship: Ship, bands: BandSet = STANDARD_BANDS, model: str = DEFAULT_MODEL
) -> ShipSourceLevels:
    """Band source levels of ``ship`` at any speed (``ship.speed_kn`` is not read), by ``model``.

    ``model`` must be speed-separable (:func:`separable_models`); another model or an
    unknown name is a one-line :class:`MuteError`.
    """
    chosen = get_model(model)
    if not isinstance(chosen, SpeedSeparableModel):
        raise MuteError(
            f"source-level model {chosen.name!r} has no speed-separable form; "
            f"planning and the maps need one of {', '.join(separable_models())}"
        )
    return chosen.source_levels(ship, bands)


def ship_source_levels(
    ship_class: str, length_m: float, bands: BandSet = STANDARD_BANDS, model: str = DEFAULT_MODEL
) -> ShipSourceLevels:
    """:func:`source_levels_of` a ship of ``ship_class`` and ``length_m`` (m).

    An unknown class or a bad length is a one-line :class:`MuteError`. Inputs the
    model needs beyond class and length take their :data:`COMPARISON_DEFAULTS`
    (reported as ``assumed_inputs``).
    """
    ship = Ship.validated(ship_class=ship_class, length_m=length_m, speed_kn=_ANY_SPEED_KN)
    return source_levels_of(ship, bands, model)


__all__ = [
    "COMPARISON_DEFAULTS",
    "CONTAINER_MIN_SPEED_KN",
    "CRUISE_MIN_LENGTH_M",
    "DEFAULT_MODEL",
    "JE_CLASSES",
    "JE_CLASS_NAMES",
    "MODELS",
    "M_PER_FT",
    "JEClass",
    "JomopansEchoModel",
    "RandiModel",
    "RossModel",
    "Ship",
    "ShipSourceLevels",
    "SourceLevelModel",
    "SourceSpectrum",
    "SpeedSeparableModel",
    "WittekindModel",
    "ais_type_table",
    "get_model",
    "je_class",
    "je_class_for_ais_type",
    "jomopans_echo",
    "separable_models",
    "ship_source_levels",
    "source_levels_of",
]
