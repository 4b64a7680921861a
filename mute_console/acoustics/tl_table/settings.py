"""Settings of a precomputed TL table: one frozen, JSON-serialisable, hashable dataclass.

Everything that changes the numbers in the table is a field here (source
positions, bands, radial fan, receiver grid, model and its options, water
column, seabed). :meth:`TLTableSettings.to_json` is canonical (sorted keys),
so its SHA-256 (:meth:`TLTableSettings.digest`) identifies the settings;
together with the data provenance it forms the table's content hash
(:mod:`.store`).
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass, field, fields, replace
from typing import TYPE_CHECKING, Any, cast

import numpy as np
from numpy.typing import NDArray

from mute_console.acoustics.bands import NOMINAL_CENTRES_HZ, STANDARD_BANDS, BandSet
from mute_console.data.seabed import DEFAULT_SEABED, REGIONAL_SEABEDS, Seabed
from mute_console.errors import MuteError

if TYPE_CHECKING:
    from mute_console.acoustics.absorption import AbsorptionFormula
    from mute_console.acoustics.propagation.base import Interference

_N_FIRST_BAND = -19
"""Band number n of the first entry of :data:`NOMINAL_CENTRES_HZ` (12.5 Hz)."""

JsonScalar = str | int | float | bool | None

BAND_MODES: tuple[str, ...] = ("semicoherent", "incoherent", "coherent", "image")
"""``mode`` values of :func:`~mute_console.acoustics.propagation.band_transmission_loss`."""
ABSORPTION_FORMULAS: tuple[str, ...] = ("francois-garrison", "thorp", "none")
"""``absorption`` values (:mod:`mute_console.acoustics.absorption`)."""


def bands_from_nominal(nominal_hz: tuple[float, ...] | list[float]) -> BandSet:
    """The decidecade bands with these ISO 266 nominal centres (Hz), ascending; unknown ones rejected."""
    index: list[int] = []
    for f in nominal_hz:
        match = [i for i, n in enumerate(NOMINAL_CENTRES_HZ) if math.isclose(n, float(f), rel_tol=1e-3)]
        if not match:
            raise MuteError(
                f"{f:g} Hz is not a nominal decidecade band centre; use one of "
                f"{', '.join(f'{n:g}' for n in NOMINAL_CENTRES_HZ)}"
            )
        index.append(match[0] + _N_FIRST_BAND)
    if len(set(index)) != len(index):
        raise MuteError("bands must not repeat")
    return BandSet(index=np.array(sorted(index), dtype=int))


@dataclass(frozen=True)
class TLTableSettings:
    """What to precompute (distances m or km as named, frequencies Hz, angles deg).

    Sources: points every ``spacing_km`` along the outbound lane centreline
    between ``start_km`` and ``end_km`` (None = its end), each repeated at the
    lateral ``offsets_km`` (+ = starboard of the outbound heading) where the
    offset point lies inside the lane corridor and is at least
    ``min_source_water_depth_m`` deep; ``max_sources`` keeps only the first
    K positions (development tables).

    Radials: ``n_radials`` grid bearings (UTM 10N grid north, clockwise) from
    0 deg, each ``radius_km`` long, the bathymetry sampled every
    ``bathymetry_step_m`` and cut where land (or the grid edge) begins.

    Receivers: ranges from ``range_min_m`` growing geometrically by
    ``range_growth`` per step until the step reaches ``range_max_step_m``,
    then evenly spaced (steps <= ``range_max_step_m``) to the radius
    (:meth:`ranges_m`); depths ``depths_m``.

    Model: ``model`` registry name with ``model_options`` (sorted
    ``(name, value)`` pairs, e.g. ``(("beams", 2000),)``), band ``mode`` and
    ``frequencies_per_band`` of :func:`band_transmission_loss`, volume
    ``absorption`` formula. Water column: ``ssp`` (``"average"`` or a cast
    name) and the absorption water properties; ``seabed`` half-space, or with
    ``seabed_model`` a regional model's types along each radial
    (:data:`~mute_console.data.seabed.REGIONAL_SEABEDS`; ``"uniform"``: ``seabed`` everywhere).
    ``tl_quantum_db``: storage resolution of TL (dB).

    The field defaults are a quick semicoherent table on one uniform seabed (small test and
    development tables start from them); the shipped table is :data:`DEFAULT_TL_SETTINGS`.
    """

    spacing_km: float = 3.0
    offsets_km: tuple[float, ...] = (0.0,)
    start_km: float = 0.0
    end_km: float | None = None
    max_sources: int | None = None
    min_source_water_depth_m: float = 15.0
    bands_hz: tuple[float, ...] = tuple(float(f) for f in STANDARD_BANDS.nominal_hz)
    n_radials: int = 36
    radius_km: float = 100.0
    bathymetry_step_m: float = 200.0
    range_min_m: float = 20.0
    range_growth: float = 1.2
    range_max_step_m: float = 1000.0
    depths_m: tuple[float, ...] = (1.0, 5.0, 10.0, 20.0, 30.0, 50.0, 75.0, 100.0)
    source_depth_m: float = 6.0
    model: str = "bellhop-multiband"
    model_options: tuple[tuple[str, JsonScalar], ...] = ()
    mode: str = "semicoherent"
    frequencies_per_band: int = 1
    absorption: str = "francois-garrison"
    ssp: str = "average"
    temperature_c: float = 10.0
    salinity_psu: float = 31.0
    ph: float = 7.8
    seabed: Seabed = field(default=DEFAULT_SEABED)
    seabed_model: str = "uniform"
    tl_quantum_db: float = 0.1

    def __post_init__(self) -> None:
        opts = dict(self.model_options)
        object.__setattr__(self, "model_options", tuple(sorted(opts.items())))
        object.__setattr__(self, "offsets_km", tuple(sorted({float(o) for o in self.offsets_km})))
        object.__setattr__(self, "bands_hz", tuple(sorted(float(f) for f in self.bands_hz)))
        object.__setattr__(self, "depths_m", tuple(float(z) for z in self.depths_m))
        problems: list[str] = []
        if not self.spacing_km > 0:
            problems.append("source spacing must be > 0 km")
        if self.start_km < 0 or (self.end_km is not None and self.end_km <= self.start_km):
            problems.append("need 0 <= start_km < end_km")
        if self.max_sources is not None and self.max_sources < 1:
            problems.append("max_sources must be >= 1")
        if self.n_radials < 1:
            problems.append("need at least one radial")
        if not 0 < self.radius_km <= 300:
            problems.append("radius must be in (0, 300] km")
        if not self.bathymetry_step_m > 0:
            problems.append("bathymetry step must be > 0 m")
        if not (0 < self.range_min_m < 1000 * self.radius_km):
            problems.append("range_min_m must be > 0 m and inside the radius")
        if not self.range_growth >= 1.0 or not self.range_max_step_m > 0:
            problems.append("range_growth must be >= 1 and range_max_step_m > 0 m")
        z = np.asarray(self.depths_m)
        if z.size == 0 or np.any(z < 0) or np.any(np.diff(z) <= 0):
            problems.append("receiver depths must be >= 0 m and strictly increasing")
        if not 0 < self.source_depth_m < self.min_source_water_depth_m:
            problems.append("source depth must be > 0 m and shallower than min_source_water_depth_m")
        if self.mode not in BAND_MODES:
            problems.append(f"mode must be one of {', '.join(BAND_MODES)}")
        if self.absorption not in ABSORPTION_FORMULAS:
            problems.append(f"absorption must be one of {', '.join(ABSORPTION_FORMULAS)}")
        if self.frequencies_per_band < 1:
            problems.append("frequencies_per_band must be >= 1")
        if self.seabed_model != "uniform" and self.seabed_model not in REGIONAL_SEABEDS:
            known = ", ".join(["uniform", *REGIONAL_SEABEDS])
            problems.append(f"seabed_model must be one of {known}")
        if not 0 < self.tl_quantum_db <= 0.1:
            problems.append("tl_quantum_db must be in (0, 0.1] dB")
        for key, value in self.model_options:
            if not isinstance(value, str | int | float | bool | type(None)):
                problems.append(f"model option {key!r} must be a JSON scalar")
        if problems:
            raise MuteError("invalid TL table settings: " + "; ".join(problems))
        bands_from_nominal(self.bands_hz)  # validates the band list

    # ------------------------------------------------------------ derived
    @property
    def band_mode(self) -> Interference:
        """``mode`` as the propagation interface's type (one of :data:`BAND_MODES`, checked when made)."""
        return cast("Interference", self.mode)

    @property
    def absorption_formula(self) -> AbsorptionFormula:
        """``absorption`` as the absorption module's type (one of :data:`ABSORPTION_FORMULAS`, checked)."""
        return cast("AbsorptionFormula", self.absorption)

    @property
    def bands(self) -> BandSet:
        """The bands (ascending)."""
        return bands_from_nominal(self.bands_hz)

    @property
    def bearings_deg(self) -> NDArray[np.float64]:
        """Radial bearings (deg, grid north, clockwise), ``n_radials`` evenly spaced from 0."""
        return np.arange(self.n_radials, dtype=np.float64) * (360.0 / self.n_radials)

    @property
    def radius_m(self) -> float:
        """Maximum radial length (m)."""
        return 1000.0 * self.radius_km

    def ranges_m(self) -> NDArray[np.float64]:
        """Receiver ranges (m, 0.1 m resolution), every step at most ``range_max_step_m``.

        Geometric from ``range_min_m`` (ratio ``range_growth``) while the step
        is shorter than ``range_max_step_m``, then evenly spaced, with steps
        just under ``range_max_step_m``, out to the radius (the last range).
        """
        radius, step_max = self.radius_m, self.range_max_step_m
        out = [self.range_min_m]
        while self.range_growth > 1.0:
            step = out[-1] * (self.range_growth - 1.0)
            if step >= step_max or out[-1] + step >= radius:
                break
            out.append(out[-1] + step)
        n = int(np.ceil((radius - out[-1]) / step_max - 1e-9))
        uniform = np.linspace(out[-1], radius, n + 1)[1:] if n > 0 else np.empty(0)
        return np.unique(np.round(np.concatenate([out, uniform]), 1))

    @property
    def model_options_dict(self) -> dict[str, JsonScalar]:
        """The model options as keyword arguments for :func:`get_model`."""
        return dict(self.model_options)

    def with_changes(self, **changes: Any) -> TLTableSettings:
        """A copy with some fields replaced (validated again)."""
        return replace(self, **changes)

    # -------------------------------------------------------- serialising
    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-compatible dict (tuples as lists, seabed as a dict, options as a dict)."""
        out = asdict(self)
        out["seabed"] = self.seabed.model_dump(mode="json")
        out["model_options"] = dict(self.model_options)
        if self.seabed_model == "uniform":
            del out["seabed_model"]  # canonical form of tables made before regional seabeds existed
        for key, value in out.items():
            if isinstance(value, tuple):
                out[key] = list(value)
        return out

    def to_json(self) -> str:
        """Canonical JSON (sorted keys, no whitespace)."""
        return json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TLTableSettings:
        """Inverse of :meth:`to_dict`; unknown keys are an error."""
        names = {f.name for f in fields(cls)}
        unknown = set(data) - names
        if unknown:
            raise MuteError(f"unknown TL table settings: {', '.join(sorted(unknown))}")
        kwargs = dict(data)
        if "seabed" in kwargs:
            kwargs["seabed"] = Seabed(**kwargs["seabed"])
        if "model_options" in kwargs:
            kwargs["model_options"] = tuple(sorted(dict(kwargs["model_options"]).items()))
        for key in ("offsets_km", "bands_hz", "depths_m"):
            if key in kwargs:
                kwargs[key] = tuple(kwargs[key])
        return cls(**kwargs)

    @classmethod
    def from_json(cls, text: str) -> TLTableSettings:
        """Inverse of :meth:`to_json`."""
        return cls.from_dict(json.loads(text))

    def digest(self) -> str:
        """SHA-256 (hex) of :meth:`to_json`."""
        return hashlib.sha256(self.to_json().encode()).hexdigest()


DEFAULT_TL_SETTINGS = TLTableSettings(
    depths_m=(1.0, 2.0, 4.0, 8.0, 12.0, 20.0, 30.0, 50.0, 75.0, 100.0),
    model="modes-bellhop",
    model_options=(
        ("beams", 8000),
        ("crossover_hz", 100.0),
        ("fan_split_deg", 30.0),
        ("method", "arrivals"),
        ("modes_frequencies_per_band", 12),
        ("modes_max_phase_speed_m_s", 5000.0),
        ("steep_beam_ratio", 0.25),
    ),
    mode="image",
    seabed_model="salish-sea-regions",
)
"""The shipped table ``assets/tl_table.nc``: 101 sources every 3 km on the outbound centreline, 36
radials of up to 100 km, 30 bands, 127 ranges x 10 depths (1-100 m, dense near the surface),
``modes-bellhop``: adiabatic normal modes for the nine bands 12.5-80 Hz (12 frequencies per band,
trapped and leaky modes to 5000 m/s), ``bellhop-multiband`` from arrivals (8000 beams, split fans)
from 100 Hz up with the surface image applied at the receiver as well as the source
(``mode="image"``), the seabed of each region along the radial (``salish-sea-regions``), 0.1 dB int16.

Measured cost of the ray bands: about 1000 CPU-s per source (650-3000 s), ~28 CPU-h for the
table, computed over several sessions with resume (``docs/tl_table.md``); the modes' bands are
computed in minutes and the ray bands can be copied from a Bellhop table with the same settings
(``mute tl precompute --reuse-bands-from``).
"""
