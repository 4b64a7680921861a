"""Propagation-model interface: one radial environment in, transmission loss out.

In the style of UnderwaterAcoustics.jl, a propagation model is a class with a
``name`` that implements one method,
:meth:`PropagationModel.transmission_loss`. Models register themselves with
:func:`register_model` (or, for a plain function, :func:`register_function_model`)
and are looked up with :func:`get_model`.

Conventions shared by every model:

* TL is in dB, positive (a loss), ``-20 log10 |p(r, z) / p(1 m)|``, shaped
  ``[n_freq, n_depth, n_range]``.
* Where there is no water - below the local seabed, or beyond the end of the
  radial (land) - TL is ``NaN``. ``+inf`` means water with exactly zero field
  (e.g. a pressure-release surface receiver in coherent mode, or no beam
  reached it).
* ``volume_absorption=True`` includes seawater absorption (Francois-Garrison
  with the environment's water properties) in the model's own way; the band
  helper :func:`band_transmission_loss` always calls models with ``False`` and
  adds a band-averaged absorption itself, so absorption is counted exactly once.

A model that can compute every band of a radial at once (one ray trace for
all bands) subclasses :class:`MultiBandPropagationModel`;
:func:`band_transmission_loss` and the precompute entry point
:func:`radial_band_tl` then call its native band method instead of one
``transmission_loss`` run per band.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mute_console.acoustics.absorption import AbsorptionFormula, band_absorption_loss_db
from mute_console.acoustics.bands import STANDARD_BANDS, BandSet
from mute_console.data.seabed import DEFAULT_SEABED, Seabed
from mute_console.errors import MuteError
from mute_console.registry import Registry

Interference = Literal["coherent", "incoherent", "semicoherent", "image"]
"""How a model combines multipath arrivals.

``coherent``: complex sum (single-frequency interference pattern).
``incoherent``: intensity sum, no phase (smooth, frequency-averaged multipath).
``semicoherent``: intensity sum of paths, but each path carries the
Lloyd-mirror (surface-image dipole) pattern of the source, which for a 6 m
source is the dominant coherent effect at low frequency.
``image``: intensity sum of eigenrays, each carrying the surface-image
interference at *both* ends, averaged over the band
(:func:`surface_image_gain`): the source's Lloyd mirror at its launch angle
and, by reciprocity, the same dipole pattern of a receiver near the
pressure-release surface at its arrival angle. Needs a model that knows each
path's angle at the receiver (Bellhop arrivals).
"""

INTERFERENCE_MODES: tuple[Interference, ...] = ("coherent", "incoherent", "semicoherent", "image")


class InvalidEnvironmentError(MuteError, ValueError):
    """A radial environment or TL request that no model can run."""


class PropagationError(MuteError):
    """A propagation model failed; ``details`` carries the model's own error text."""

    def __init__(self, message: str, details: str = "") -> None:
        super().__init__(f"{message}\n{details}".rstrip())
        self.details = details


def _readonly(values: ArrayLike, name: str) -> NDArray[np.float64]:
    arr = np.array(values, dtype=float, copy=True).reshape(-1)
    if arr.size == 0 or not np.all(np.isfinite(arr)):
        raise InvalidEnvironmentError(f"{name} must be a non-empty array of finite numbers")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class RadialEnvironment:
    """The ocean along one radial from a source, for a 2-D (range, depth) model.

    ``range_m`` / ``depth_m``: bathymetry (m), ranges strictly increasing from
    0 (the source) to where land begins: the radial simply ends there and
    there is no water beyond ``range_m[-1]``. Depths must be > 0 (m, positive
    down), linearly interpolated between points.

    ``ssp_depth_m`` / ``ssp_speed_m_s``: one sound-speed profile (m, m/s) for
    the whole radial, starting at the surface (0 m); if it stops above the
    deepest bottom it is extended there with its last value.

    ``temperature_c``, ``salinity_psu``, ``ph``: water properties used for
    volume absorption only (defaults: Haro Strait, well mixed, ~10 degC,
    ~31 psu, pH ~7.8).

    ``seabed_segments``: optional range-dependent seabed, ``((start_m,
    seabed), ...)`` with starts increasing from 0 (m): each half-space holds
    from its start to the next one's. Empty (default): ``seabed`` everywhere.
    When given, ``seabed`` must be the first segment's (the one under the source).
    """

    range_m: NDArray[np.float64]
    depth_m: NDArray[np.float64]
    ssp_depth_m: NDArray[np.float64]
    ssp_speed_m_s: NDArray[np.float64]
    seabed: Seabed = field(default=DEFAULT_SEABED)
    source_depth_m: float = 6.0
    temperature_c: float = 10.0
    salinity_psu: float = 31.0
    ph: float = 7.8
    seabed_segments: tuple[tuple[float, Seabed], ...] = ()

    def __post_init__(self) -> None:
        segs = tuple((float(start), bed) for start, bed in self.seabed_segments)
        if segs:
            starts = np.array([start for start, _ in segs])
            if starts[0] != 0.0 or np.any(np.diff(starts) <= 0):
                raise InvalidEnvironmentError("seabed segments must start at 0 m and increase strictly")
            if segs[0][1] != self.seabed:
                raise InvalidEnvironmentError("seabed must be the first seabed segment's (under the source)")
        object.__setattr__(self, "seabed_segments", segs)
        r = _readonly(self.range_m, "range_m")
        d = _readonly(self.depth_m, "depth_m")
        if r.size != d.size or r.size < 2:
            raise InvalidEnvironmentError("range_m and depth_m need the same length (at least 2 points)")
        if r[0] != 0.0 or np.any(np.diff(r) <= 0):
            raise InvalidEnvironmentError("range_m must start at 0 m (the source) and increase strictly")
        if np.any(d <= 0):
            raise InvalidEnvironmentError(
                "depth_m must be > 0 m everywhere (end the radial where land begins)"
            )
        if not 0.0 < self.source_depth_m < d[0]:
            raise InvalidEnvironmentError(
                f"source depth {self.source_depth_m} m must be inside the water column at the source "
                f"(0-{d[0]:g} m)"
            )
        zc = _readonly(self.ssp_depth_m, "ssp_depth_m")
        cc = _readonly(self.ssp_speed_m_s, "ssp_speed_m_s")
        if zc.size != cc.size or zc[0] != 0.0 or np.any(np.diff(zc) <= 0):
            raise InvalidEnvironmentError(
                "the sound-speed profile must start at 0 m, depths increasing strictly"
            )
        if np.any((cc < 1300.0) | (cc > 1700.0)):
            raise InvalidEnvironmentError("sound speeds must lie in 1300-1700 m/s")
        if zc[-1] < d.max():
            zc = _readonly(np.append(zc, d.max()), "ssp_depth_m")
            cc = _readonly(np.append(cc, cc[-1]), "ssp_speed_m_s")
        for name, value in (("range_m", r), ("depth_m", d), ("ssp_depth_m", zc), ("ssp_speed_m_s", cc)):
            object.__setattr__(self, name, value)

    @classmethod
    def flat(
        cls,
        depth_m: float,
        max_range_m: float,
        sound_speed_m_s: float = 1480.0,
        **kwargs: Any,
    ) -> RadialEnvironment:
        """A constant-depth (m), isovelocity (m/s) radial out to ``max_range_m`` (m)."""
        return cls(
            range_m=np.array([0.0, float(max_range_m)]),
            depth_m=np.array([float(depth_m), float(depth_m)]),
            ssp_depth_m=np.array([0.0, float(depth_m)]),
            ssp_speed_m_s=np.array([sound_speed_m_s, sound_speed_m_s]),
            **kwargs,
        )

    @property
    def max_range_m(self) -> float:
        """Range where the radial ends (m)."""
        return float(self.range_m[-1])

    @property
    def max_depth_m(self) -> float:
        """Deepest bottom along the radial (m)."""
        return float(self.depth_m.max())

    @property
    def absorption_depth_m(self) -> float:
        """Depth used for the (weak) pressure dependence of absorption: half the mean water depth (m)."""
        return 0.5 * float(np.mean(self.depth_m))

    def seabed_at(self, ranges_m: ArrayLike) -> list[Seabed]:
        """The half-space under each range (m)."""
        r = np.atleast_1d(np.asarray(ranges_m, dtype=float))
        if not self.seabed_segments:
            return [self.seabed] * r.size
        starts = np.array([start for start, _ in self.seabed_segments])
        index = np.clip(np.searchsorted(starts, r, side="right") - 1, 0, starts.size - 1)
        return [self.seabed_segments[int(i)][1] for i in index]

    def sound_speed_at(self, depth_m: ArrayLike) -> NDArray[np.float64]:
        """Sound speed (m/s) at depths (m), linear interpolation."""
        return np.interp(np.asarray(depth_m, dtype=float), self.ssp_depth_m, self.ssp_speed_m_s)

    def bottom_depth_at(self, ranges_m: ArrayLike) -> NDArray[np.float64]:
        """Water depth (m) at ranges (m); NaN beyond the end of the radial."""
        r = np.asarray(ranges_m, dtype=float)
        out = np.interp(r, self.range_m, self.depth_m)
        return np.where((r >= 0) & (r <= self.max_range_m), out, np.nan)

    def water_mask(self, ranges_m: ArrayLike, depths_m: ArrayLike) -> NDArray[np.bool_]:
        """True where (depth, range) is in water, shape ``[n_depth, n_range]`` (m, m)."""
        bottom = self.bottom_depth_at(ranges_m)
        z = np.asarray(depths_m, dtype=float)
        with np.errstate(invalid="ignore"):
            return (z[:, None] >= 0.0) & (z[:, None] <= bottom[None, :])


def as_request(
    frequencies_hz: ArrayLike, ranges_m: ArrayLike, depths_m: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Validate a TL request: frequencies (Hz) > 0, ranges (m) > 0 increasing, depths (m) >= 0 increasing."""
    f = np.atleast_1d(np.asarray(frequencies_hz, dtype=float))
    r = np.atleast_1d(np.asarray(ranges_m, dtype=float))
    z = np.atleast_1d(np.asarray(depths_m, dtype=float))
    if f.ndim != 1 or np.any(~np.isfinite(f)) or np.any(f <= 0):
        raise InvalidEnvironmentError("frequencies must be a 1-D array of positive numbers (Hz)")
    if r.ndim != 1 or np.any(~np.isfinite(r)) or np.any(r <= 0) or np.any(np.diff(r) <= 0):
        raise InvalidEnvironmentError("receiver ranges must be positive and strictly increasing (m)")
    if z.ndim != 1 or np.any(~np.isfinite(z)) or np.any(z < 0) or np.any(np.diff(z) <= 0):
        raise InvalidEnvironmentError("receiver depths must be >= 0 and strictly increasing (m)")
    return f, r, z


class PropagationModel(ABC):
    """A propagation model: a name plus one method, :meth:`transmission_loss`."""

    name: ClassVar[str]

    @abstractmethod
    def transmission_loss(
        self,
        env: RadialEnvironment,
        frequencies_hz: ArrayLike,
        ranges_m: ArrayLike,
        depths_m: ArrayLike,
        *,
        mode: Interference = "coherent",
        volume_absorption: bool = True,
        band_edges_hz: ArrayLike | None = None,
    ) -> NDArray[np.float64]:
        """TL (dB, positive) shaped ``[n_freq, n_depth, n_range]``; NaN where there is no water.

        ``frequencies_hz`` (Hz), ``ranges_m`` (m, > 0, increasing), ``depths_m``
        (m, >= 0, increasing). ``mode``: see :data:`Interference`.
        ``band_edges_hz``: optional ``[n_freq, 2]`` lower/upper edges (Hz); with
        ``mode="semicoherent"`` the Lloyd-mirror source pattern is then the
        intensity average over each band instead of its value at one frequency.
        """

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name!r}>"


class MultiBandPropagationModel(PropagationModel):
    """A model with a native all-bands-at-once method, used by :func:`band_transmission_loss`.

    :meth:`band_transmission_loss` has the semantics of the module-level
    :func:`band_transmission_loss` (same arguments, band TL in dB shaped
    ``[n_band, n_depth, n_range]``, NaN off-water, volume absorption counted
    exactly once) but may share one propagation run between all bands.
    """

    @abstractmethod
    def band_transmission_loss(
        self,
        env: RadialEnvironment,
        bands: BandSet,
        ranges_m: ArrayLike,
        depths_m: ArrayLike,
        *,
        mode: Interference = "semicoherent",
        frequencies_per_band: int = 1,
        absorption: AbsorptionFormula = "francois-garrison",
    ) -> NDArray[np.float64]:
        """Band TL (dB) ``[n_band, n_depth, n_range]``: ranges (m) > 0, depths (m) >= 0."""


class CoherentBandModel(MultiBandPropagationModel):
    """A full-wave model whose band TL is the intensity mean of its coherent field over each band.

    Subclasses implement :meth:`transmission_loss` for ``mode="coherent"`` and set
    ``frequencies_per_band`` (used when the caller asks for one frequency per band: a single
    frequency would keep its interference nulls) and ``last_cpu_s`` (CPU s of the last call).
    The band TL adds band-averaged absorption over the horizontal range once; ``mode``
    ``"coherent"`` and ``"image"`` both mean this average (the surface images at both ends are
    in the field itself), the ray notions are refused.
    """

    frequencies_per_band: int
    last_cpu_s: float

    def band_transmission_loss(
        self,
        env: RadialEnvironment,
        bands: BandSet,
        ranges_m: ArrayLike,
        depths_m: ArrayLike,
        *,
        mode: Interference = "image",
        frequencies_per_band: int = 1,
        absorption: AbsorptionFormula = "francois-garrison",
    ) -> NDArray[np.float64]:
        """Band TL (dB) ``[n_band, n_depth, n_range]``, one coherent run per band's frequencies."""
        if mode not in ("coherent", "image"):
            raise InvalidEnvironmentError(
                f"{self.name} band TL is the band-averaged coherent field (mode 'coherent' or "
                f"'image'), not {mode!r}"
            )
        _, r, z = as_request(bands.centre_hz, ranges_m, depths_m)
        n_sub = self.frequencies_per_band if frequencies_per_band == 1 else int(frequencies_per_band)
        freqs, lo, hi = subband_edges(bands, n_sub)
        out = np.empty((freqs.size, z.size, r.size))
        cpu = 0.0
        for b in range(len(bands)):
            sub = slice(b * n_sub, (b + 1) * n_sub)
            out[sub] = self.transmission_loss(env, freqs[sub], r, z, mode="coherent", volume_absorption=False)
            cpu += self.last_cpu_s
        self.last_cpu_s = cpu
        out += radial_absorption_db(env, lo, hi, r, absorption)[:, None, :]
        return average_subbands(out, len(bands))


class TLFunction(Protocol):
    """Signature of a plain-function model for :func:`register_function_model`."""

    def __call__(
        self,
        env: RadialEnvironment,
        frequencies_hz: NDArray[np.float64],
        ranges_m: NDArray[np.float64],
        depths_m: NDArray[np.float64],
        *,
        mode: Interference,
        volume_absorption: bool,
        band_edges_hz: NDArray[np.float64] | None,
    ) -> NDArray[np.float64]: ...


MODELS: Registry[PropagationModel] = Registry("propagation model")
"""The propagation models by name; each is its class, so :func:`get_model` builds a new instance."""


def register_model[M: type[PropagationModel]](cls: M) -> M:
    """Class decorator: make ``cls`` available as ``get_model(cls.name, **options)``."""
    name = getattr(cls, "name", None)
    if not isinstance(name, str) or not name:
        raise TypeError(f"{cls.__name__} needs a class attribute `name`")
    MODELS.register(name, cls)
    return cls


def register_function_model(name: str, function: TLFunction) -> None:
    """Register a plain TL function as a model: the one-function way to add a model.

    The function receives validated arrays and must return ``[n_freq, n_depth,
    n_range]`` TL in dB; NaN masking of land/seabed is applied afterwards.
    """

    class _FunctionModel(PropagationModel):
        def transmission_loss(
            self,
            env: RadialEnvironment,
            frequencies_hz: ArrayLike,
            ranges_m: ArrayLike,
            depths_m: ArrayLike,
            *,
            mode: Interference = "coherent",
            volume_absorption: bool = True,
            band_edges_hz: ArrayLike | None = None,
        ) -> NDArray[np.float64]:
            f, r, z = as_request(frequencies_hz, ranges_m, depths_m)
            edges = None if band_edges_hz is None else check_band_edges(band_edges_hz, f)
            tl = np.asarray(
                function(env, f, r, z, mode=mode, volume_absorption=volume_absorption, band_edges_hz=edges),
                dtype=float,
            )
            if tl.shape != (f.size, z.size, r.size):
                expected = (f.size, z.size, r.size)
                raise PropagationError(f"model {name!r} returned shape {tl.shape}, expected {expected}")
            return np.where(env.water_mask(r, z)[None], tl, np.nan)

    _FunctionModel.name = name
    _FunctionModel.__name__ = _FunctionModel.__qualname__ = f"FunctionModel_{name}"
    MODELS.register(name, _FunctionModel)


def available_models() -> tuple[str, ...]:
    """Names of the registered models, sorted."""
    return tuple(sorted(MODELS.names()))


def get_model(name: str, **options: Any) -> PropagationModel:
    """A new instance of the model registered as ``name``, built with ``options``.

    An unknown name is an :class:`~mute_console.registry.UnknownNameError` listing the known ones.
    """
    return MODELS.get(name, **options)


def check_band_edges(band_edges_hz: ArrayLike, frequencies_hz: NDArray[np.float64]) -> NDArray[np.float64]:
    """``[n_freq, 2]`` band edges (Hz) that contain their frequencies."""
    edges = np.asarray(band_edges_hz, dtype=float)
    if edges.shape != (frequencies_hz.size, 2):
        raise InvalidEnvironmentError(f"band_edges_hz must be shaped ({frequencies_hz.size}, 2)")
    lo, hi = edges[:, 0], edges[:, 1]
    if np.any(lo <= 0) or np.any(lo > frequencies_hz) or np.any(hi < frequencies_hz):
        raise InvalidEnvironmentError("each band must be 0 < lower <= frequency <= upper (Hz)")
    return edges


def _band_mean_cos(beta: NDArray[np.float64], lower_hz: float, upper_hz: float) -> NDArray[np.float64]:
    """Mean of ``cos(beta f)`` for f uniform in [lower_hz, upper_hz] (beta in rad/Hz)."""
    return np.cos(0.5 * beta * (upper_hz + lower_hz)) * np.sinc(0.5 * beta * (upper_hz - lower_hz) / np.pi)


def lloyd_mirror_gain_db(
    angles_deg: ArrayLike,
    source_depth_m: float,
    sound_speed_m_s: float,
    lower_hz: float,
    upper_hz: float,
    floor_db: float = -100.0,
) -> NDArray[np.float64]:
    """Lloyd-mirror intensity factor (dB) of a source under a pressure-release surface.

    Per path leaving the source at ``angles_deg`` (deg from horizontal), the
    factor is ``2 sin^2(k z_s sin(angle))`` - the source and its surface image
    summed coherently, relative to the two paths summed incoherently - with
    ``k = 2 pi f / c``. It is averaged over frequency uniformly between
    ``lower_hz`` and ``upper_hz`` (Hz; equal edges give the single-frequency
    pattern Bellhop's semi-coherent mode uses). It tends to 0 dB
    (incoherent) when the band spans many lobes and to the deep low-frequency
    dipole notch near the horizontal. Floored at ``floor_db``.
    """
    if upper_hz < lower_hz or lower_hz <= 0:
        raise ValueError("need 0 < lower_hz <= upper_hz")
    sin_angle = np.sin(np.radians(np.asarray(angles_deg, dtype=float)))
    b = 2.0 * np.pi * source_depth_m * sin_angle / sound_speed_m_s  # rad per Hz
    factor = 1.0 - _band_mean_cos(2.0 * b, lower_hz, upper_hz)  # mean over f of 2 sin^2(b f)
    with np.errstate(divide="ignore"):
        return np.maximum(10.0 * np.log10(np.maximum(factor, 0.0)), floor_db)


def surface_image_gain(
    launch_angle_deg: ArrayLike,
    arrival_angle_deg: ArrayLike,
    source_depth_m: float,
    receiver_depth_m: ArrayLike,
    source_sound_speed_m_s: float,
    receiver_sound_speed_m_s: ArrayLike,
    lower_hz: float,
    upper_hz: float,
    floor: float = 1e-10,
) -> NDArray[np.float64]:
    """Band-averaged intensity factor of surface images at both ends of a path (linear, not dB).

    A path leaving a source at depth ``z_s`` at angle ``a`` and reaching a
    receiver at depth ``z_r`` at angle ``b`` (deg from horizontal) has three
    partners that differ only by one reflection from the pressure-release
    surface next to the source, next to the receiver, or both. Summed
    coherently the four give ``|1 - e^{2i k z_s sin a}|^2 |1 - e^{2i k z_r sin b}|^2``
    = ``16 sin^2(k z_s sin a) sin^2(k z_r sin b)`` times one path's intensity,
    i.e. ``4 sin^2(.) sin^2(.)`` relative to the four summed incoherently
    (``k = 2 pi f / c`` with the sound speed at each end). The factor returned is
    that ratio averaged over f uniform in [lower_hz, upper_hz] (Hz), in closed
    form: with ``x = 2 k z_s sin a`` and ``y = 2 k z_r sin b``,
    ``4 sin^2(x/2) sin^2(y/2) = 1 - cos x - cos y + (cos(x - y) + cos(x + y)) / 2``.
    It is the band average of the exact coherent image sum, tends to 1
    (incoherent) when the band spans many lobes, and to the dipole-squared
    suppression ``(k z_s sin a)^2 (k z_r sin b)^2`` near the surface at low
    frequency. Floored at ``floor``.
    """
    if upper_hz < lower_hz or lower_hz <= 0:
        raise ValueError("need 0 < lower_hz <= upper_hz")
    sa = np.sin(np.radians(np.asarray(launch_angle_deg, dtype=float)))
    sb = np.sin(np.radians(np.asarray(arrival_angle_deg, dtype=float)))
    x = 4.0 * np.pi * source_depth_m * sa / source_sound_speed_m_s  # rad per Hz
    y = 4.0 * np.pi * np.asarray(receiver_depth_m, dtype=float) * sb / np.asarray(receiver_sound_speed_m_s)
    factor = (
        1.0
        - _band_mean_cos(x, lower_hz, upper_hz)
        - _band_mean_cos(y, lower_hz, upper_hz)
        + 0.5 * (_band_mean_cos(x - y, lower_hz, upper_hz) + _band_mean_cos(x + y, lower_hz, upper_hz))
    )
    return np.asarray(np.maximum(factor, floor))


BandMode = Interference
"""Interference modes accepted by :func:`band_transmission_loss` (same names as for models)."""


def band_transmission_loss(
    model: PropagationModel | str,
    env: RadialEnvironment,
    bands: BandSet,
    ranges_m: ArrayLike,
    depths_m: ArrayLike,
    *,
    mode: BandMode = "semicoherent",
    frequencies_per_band: int = 1,
    absorption: AbsorptionFormula = "francois-garrison",
    native: bool = True,
) -> NDArray[np.float64]:
    """TL (dB) representative of each decidecade band, shape ``[n_band, n_depth, n_range]``.

    Each band is split into ``frequencies_per_band`` equal sub-bands (Hz); the
    model runs once per sub-band centre and the band TL is the mean intensity
    over sub-bands, ``-10 log10 mean 10**(-TL/10)`` (a flat source spectrum
    within the band). NaN where there is no water.

    Default ``mode="semicoherent"`` with one run per band: multipath is summed
    incoherently (no single-frequency interference nulls, which a third-octave
    band of a broadband ship source averages out), while each path keeps the
    Lloyd-mirror pattern of the 6 m source *averaged over the band* (the
    surface-image cancellation that makes a shallow source a weak
    low-frequency radiator at shallow angles; the project's ship source levels
    are monopole levels, so this must come from the propagation model). At
    high frequency the band-averaged pattern tends to 0 dB and this equals
    incoherent TL. Against band-averaged normal modes (KRAKENC, flat 200 m,
    ``bench/bench_radials.py``) it is within ~3 dB from the 31.5 Hz band up
    (-8 dB at 12.5 Hz, 20 m), where incoherent TL reads 5-35 dB too little
    loss below 125 Hz. ``"incoherent"`` drops the Lloyd mirror;
    ``"coherent"`` with several frequencies per band is the brute-force
    alternative (one run per frequency; with one frequency it is a
    single-frequency TL, not a band TL).

    Volume ``absorption`` (formula name, or ``"none"``) is added here, once:
    models run with ``volume_absorption=False`` and the loss
    ``alpha(f) * range`` is intensity-averaged over each sub-band, using the
    environment's water properties.

    A :class:`MultiBandPropagationModel` computes all bands with its own
    native method (one propagation run for every band) unless
    ``native=False``, which forces the per-band path above.
    """
    if isinstance(model, str):
        model = get_model(model)
    if mode not in INTERFERENCE_MODES:
        raise InvalidEnvironmentError(f"unknown mode {mode!r}; use one of {INTERFERENCE_MODES}")
    if frequencies_per_band < 1:
        raise InvalidEnvironmentError("frequencies_per_band must be >= 1")
    _, r, z = as_request(bands.centre_hz, ranges_m, depths_m)
    if mode == "image" and not (native and isinstance(model, MultiBandPropagationModel)):
        raise InvalidEnvironmentError(
            "mode 'image' needs a model with a native band method (e.g. bellhop-multiband), "
            f"not {model.name!r}"
        )
    if native and isinstance(model, MultiBandPropagationModel):
        return model.band_transmission_loss(
            env, bands, r, z, mode=mode, frequencies_per_band=frequencies_per_band, absorption=absorption
        )
    n_sub = int(frequencies_per_band)
    freqs, sub_lo, sub_hi = subband_edges(bands, n_sub)
    tl = model.transmission_loss(
        env,
        freqs,
        r,
        z,
        mode=mode,
        volume_absorption=False,
        band_edges_hz=np.stack([sub_lo, sub_hi], axis=1) if mode == "semicoherent" else None,
    )
    absorption_db = radial_absorption_db(env, sub_lo, sub_hi, r, absorption)
    return average_subbands(tl + absorption_db[:, None, :], len(bands))


def radial_absorption_db(
    env: RadialEnvironment,
    lower_hz: NDArray[np.float64],
    upper_hz: NDArray[np.float64],
    ranges_m: NDArray[np.float64],
    formula: AbsorptionFormula,
) -> NDArray[np.float64]:
    """Band-averaged volume absorption (dB) ``[n_band, n_range]`` over horizontal ranges (m), in the
    radial's water (temperature, salinity, pH, half its mean depth)."""
    return band_absorption_loss_db(
        lower_hz, upper_hz, ranges_m, formula,
        temperature_c=env.temperature_c, salinity_psu=env.salinity_psu,
        depth_m=env.absorption_depth_m, ph=env.ph,
    )  # fmt: skip


def subband_edges(
    bands: BandSet, frequencies_per_band: int
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Sub-band frequencies, lower and upper edges (Hz), each ``[n_band * frequencies_per_band]``.

    Each band is split into ``frequencies_per_band`` equal widths (Hz), band
    by band; with one per band the frequency is the exact decidecade centre,
    otherwise each sub-band's midpoint.
    """
    n_sub = int(frequencies_per_band)
    if n_sub < 1:
        raise InvalidEnvironmentError("frequencies_per_band must be >= 1")
    lo, hi = bands.lower_hz, bands.upper_hz
    steps = np.arange(n_sub + 1) / n_sub
    sub_edges = lo[:, None] + (hi - lo)[:, None] * steps[None, :]  # [band, n_sub + 1], equal Hz widths
    sub_lo = sub_edges[:, :-1].reshape(-1)
    sub_hi = sub_edges[:, 1:].reshape(-1)
    freqs = bands.centre_hz.copy() if n_sub == 1 else 0.5 * (sub_lo + sub_hi)
    return freqs, sub_lo, sub_hi


def average_subbands(tl_db: NDArray[np.float64], n_band: int) -> NDArray[np.float64]:
    """Band TL (dB) from sub-band TL ``[n_band * n_sub, ...]``: ``-10 log10`` of the mean intensity.

    inf TL (no field) counts as zero intensity; NaN (no water) stays NaN.
    """
    intensity = 10.0 ** (-np.asarray(tl_db, dtype=float) / 10.0)
    mean = intensity.reshape(n_band, -1, *intensity.shape[1:]).mean(axis=1)
    with np.errstate(divide="ignore"):
        return np.asarray(-10.0 * np.log10(mean))


def radial_band_tl(
    model: PropagationModel | str,
    env: RadialEnvironment,
    ranges_m: ArrayLike,
    depths_m: ArrayLike,
    *,
    bands: BandSet = STANDARD_BANDS,
    mode: BandMode = "semicoherent",
    frequencies_per_band: int = 1,
    absorption: AbsorptionFormula = "francois-garrison",
    **model_options: Any,
) -> NDArray[np.float64]:
    """Band TL (dB) of one radial, ``[n_band, n_depth, n_range]``: the precompute pipeline's one call.

    ``model``: a model instance, or a registered name built with
    ``model_options`` (e.g. ``radial_band_tl("bellhop-multiband", env, r, z,
    beams=2000)``). ``ranges_m`` (m, > 0, increasing), ``depths_m`` (m, >= 0,
    increasing); ``bands`` default: the paper's 30 bands, 12.5 Hz - 10 kHz.
    Dispatches through :func:`band_transmission_loss`, so a
    :class:`MultiBandPropagationModel` runs once for all bands and any other
    model once per band. NaN where there is no water.
    """
    if isinstance(model, str):
        model = get_model(model, **model_options)
    elif model_options:
        raise TypeError("model_options are only accepted with a model name")
    return band_transmission_loss(
        model,
        env,
        bands,
        ranges_m,
        depths_m,
        mode=mode,
        frequencies_per_band=frequencies_per_band,
        absorption=absorption,
    )
