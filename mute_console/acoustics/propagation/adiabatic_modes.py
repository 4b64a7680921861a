"""Adiabatic normal modes: the full-wave model for the low bands, range dependent and cheap.

The field of a point source in water whose depth changes slowly with range is a
sum of the local normal modes of each water column, each keeping its own
amplitude and accumulating its own phase (Jensen et al., *Computational Ocean
Acoustics*, 2nd ed., section 5.10, the adiabatic approximation):

``p(r, z) = 4 pi / sqrt(8 pi r) * sum_m phi_m(z_s; 0) phi_m(z; r) exp(-i int_0^r k_m dr') / sqrt(kbar_m)``

with ``kbar_m = (1/r) int_0^r k_m dr'`` and TL ``= -20 log10 |p|`` (re 1 m).
``phi_m`` and ``k_m`` (complex, ``Im k < 0``: the modes' attenuation) are the
local modes of a flat waveguide with the water depth and seabed found at that
range: KRAKENC (pelagic 0.5, trapped and leaky modes up to
``max_phase_speed_m_s``) solves them once per *node* of a geometric grid of
water depths (ratio ``node_ratio``) and seabed, and a radial reads them by
linear interpolation in depth between its two bracketing nodes. The nodes are
kept for the process (:data:`NODE_CACHE_SIZE` of them), so the radials of a table share
them: a table needs a few thousand KRAKENC runs of a few ms each, not one per radial.

Where the water shoals past a mode's cut-off, KRAKENC stops finding it (or it
is leaky and decays fast); a mode missing at either node of an interval is
dropped from there on (its energy is lost to the seabed, as adiabatic theory
has it). Mode coupling at steep slopes is neglected: this is what the model
gets wrong, and why it is checked against RAM PE on real radials
(``docs/propagation_modes.md``). Receivers nearer than ``near_field_wavelengths``
wavelengths, where a modal sum in its far-field form fails, get the
free-field point source and its pressure-release surface image instead.

The band TL (:meth:`AdiabaticModesModel.band_transmission_loss`) is the
intensity mean of the coherent field at ``frequencies_per_band`` frequencies
spread evenly over each band, plus band-averaged Francois-Garrison absorption
over the horizontal range: the same band average the KRAKEN reference and RAM
PE use. The surface interference at both ends is in the modes themselves.
"""

from __future__ import annotations

import warnings
from collections import OrderedDict
from dataclasses import dataclass
from threading import Lock
from time import process_time
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mute_console.acoustics.propagation.base import (
    CoherentBandModel,
    Interference,
    InvalidEnvironmentError,
    PropagationError,
    RadialEnvironment,
    as_request,
    radial_absorption_db,
    register_model,
)
from mute_console.data.seabed import Seabed

NODE_CACHE_SIZE = 20000
"""Mode nodes (one water depth, seabed and frequency set) kept per process."""
FALLBACK_PHASE_SPEEDS_M_S: tuple[float, ...] = (4000.0, 3000.0, 2400.0, 2000.0)
"""Upper ends of the phase-speed window (m/s) tried when KRAKENC refuses the requested one."""
MIN_NODE_DEPTH_M = 1.0
"""Shallowest node (m); water shallower than this carries no modes at these frequencies."""


@dataclass(frozen=True)
class _Node:
    """Local modes of one flat waveguide at each requested frequency.

    ``k[f]``: complex wavenumbers (rad/m, ``Im < 0``), ``phi[f]``: eigenfunctions
    ``[sample depth, mode]`` at the requested depths (below the bottom: the bottom
    value, decaying into the half-space for trapped modes).
    """

    k: tuple[NDArray[np.complex128], ...]
    phi: tuple[NDArray[np.complex128], ...]


_NODES: OrderedDict[tuple[Any, ...], _Node] = OrderedDict()
_NODES_LOCK = Lock()


def _kraken_document(
    frequencies_hz: NDArray[np.float64],
    depth_m: float,
    seabed: Seabed,
    ssp_depth_m: NDArray[np.float64],
    ssp_speed_m_s: NDArray[np.float64],
    sample_depths_m: NDArray[np.float64],
    max_phase_speed_m_s: float,
) -> dict[str, Any]:
    """pelagic's KRAKEN JSON case for a flat waveguide ``depth_m`` deep (m) over ``seabed``."""
    keep = ssp_depth_m < depth_m
    z = np.append(ssp_depth_m[keep], depth_m)
    c = np.append(ssp_speed_m_s[keep], np.interp(depth_m, ssp_depth_m, ssp_speed_m_s))
    return {
        "pelagic": 2,
        "model": "kraken",
        "title": "mute-console mode node",
        "frequency": [float(f) for f in frequencies_hz],
        "interpolation": "c_linear",
        "media": [{"to": float(depth_m), "ssp": [[float(a), float(b)] for a, b in zip(z, c, strict=True)]}],
        "surface": "vacuum",
        "bottom": {
            "type": "halfspace",
            "cp": seabed.compressional_speed_m_s,
            "rho": seabed.density_g_cm3,
            "ap": seabed.compressional_attenuation_db_per_wavelength,
        },
        "source": {"depth": [float(min(1.0, 0.5 * depth_m))]},
        "receivers": {"depth": [float(v) for v in sample_depths_m], "range": [1000.0]},
        "kraken": {
            "solver": "krakenc",
            "phase_speed": [float(c.min()) - 50.0, float(max_phase_speed_m_s)],
            "max_range": 1000.0,
            "mode_limit": 9999,
        },
    }


def _run_kraken(
    frequencies_hz: NDArray[np.float64],
    depth_m: float,
    seabed: Seabed,
    ssp_depth_m: NDArray[np.float64],
    ssp_speed_m_s: NDArray[np.float64],
    sample_depths_m: NDArray[np.float64],
    max_phase_speed_m_s: float,
) -> list[Any]:
    """pelagic ``Modes`` per frequency (None where KRAKENC finds none).

    All frequencies run as one case; if KRAKENC refuses it (typically "mode
    count changed during mesh refinement" when the phase-speed window ends near
    a leaky root), each frequency runs alone with the window's upper end
    lowered step by step (:data:`FALLBACK_PHASE_SPEEDS_M_S`), down to trapped
    modes only. A lower window drops only the steepest, fastest-decaying modes.
    """
    import pelagic

    def run(freqs: NDArray[np.float64], limit: float) -> list[Any]:
        doc = _kraken_document(freqs, depth_m, seabed, ssp_depth_m, ssp_speed_m_s, sample_depths_m, limit)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            result = pelagic.kraken.Case.from_dict(doc).run()
        return [fr.profiles[0].modes for fr in result.frequencies]

    try:
        return run(frequencies_hz, max_phase_speed_m_s)
    except pelagic.PelagicError:
        pass
    trapped = seabed.compressional_speed_m_s - 0.01
    limits = [c for c in FALLBACK_PHASE_SPEEDS_M_S if c < max_phase_speed_m_s and c > trapped]
    limits = [max_phase_speed_m_s * 0.97, *limits, trapped, trapped - 1.0]
    out: list[Any] = []
    for f in frequencies_hz:
        found = None
        for limit in limits:
            try:
                found = run(np.array([f]), limit)[0]
                break
            except pelagic.PelagicError:
                continue
        out.append(found)
    return out


def _sample_rows(returned_m: NDArray[np.float64], wanted_m: NDArray[np.float64]) -> NDArray[np.intp]:
    """Row of each wanted sample depth (m) among the depths KRAKEN returned (single precision there)."""
    rows = np.abs(returned_m[None, :] - wanted_m[:, None]).argmin(axis=1)
    if np.any(np.abs(returned_m[rows] - wanted_m) > 1e-3 * np.maximum(1.0, wanted_m)):
        raise PropagationError("KRAKENC returned other mode depths than were asked for")
    return rows


def _solve_node(
    frequencies_hz: NDArray[np.float64],
    depth_m: float,
    seabed: Seabed,
    ssp_depth_m: NDArray[np.float64],
    ssp_speed_m_s: NDArray[np.float64],
    depths_m: NDArray[np.float64],
    max_phase_speed_m_s: float,
) -> _Node:
    """KRAKENC modes of one node; a frequency KRAKENC cannot solve has no modes (empty arrays)."""
    inside = depths_m[depths_m < depth_m]
    sample = np.unique(np.concatenate([[min(0.5, 0.5 * depth_m)], inside, [depth_m]]))
    empty_k = np.zeros(0, complex)
    empty_phi = np.zeros((depths_m.size, 0), complex)
    per_freq = _run_kraken(
        frequencies_hz, depth_m, seabed, ssp_depth_m, ssp_speed_m_s, sample, max_phase_speed_m_s
    )
    ks: list[NDArray[np.complex128]] = []
    phis: list[NDArray[np.complex128]] = []
    for f, modes in zip(frequencies_hz, per_freq, strict=True):
        k = np.zeros(0, complex) if modes is None else np.asarray(modes.wavenumbers, dtype=complex)
        if modes is None or k.size == 0:
            ks.append(empty_k)
            phis.append(empty_phi)
            continue
        at = _sample_rows(np.asarray(modes.depths_m, dtype=float), sample)
        ef = np.asarray(modes.eigenfunctions, dtype=complex)[at]  # [sample depth, mode], as `sample`
        # one sign per mode: positive just below the surface, so neighbouring nodes interpolate
        sign = np.where(ef[0].real < 0.0, -1.0, 1.0)
        ef = ef * sign[None, :]
        bottom = ef[-1]
        row = {float(d): i for i, d in enumerate(sample)}
        omega = 2.0 * np.pi * float(f)
        gamma = np.sqrt(k**2 - (omega / seabed.compressional_speed_m_s) ** 2)
        decay = np.maximum(np.real(gamma), 0.0)
        phi = np.empty((depths_m.size, k.size), complex)
        for iz, z in enumerate(depths_m):
            if z < depth_m:
                phi[iz] = ef[row[float(z)]]
            else:
                phi[iz] = bottom * np.exp(-decay * (float(z) - depth_m))
        ks.append(k)
        phis.append(phi)
    return _Node(tuple(ks), tuple(phis))


@register_model
class AdiabaticModesModel(CoherentBandModel):
    """Adiabatic normal modes (KRAKENC local modes through pelagic), coherent, range dependent.

    Options: ``frequencies_per_band`` (8) used by the band method when the caller
    asks for one frequency per band; ``max_phase_speed_m_s`` (3000 m/s) upper end
    of the modes' phase-speed window (trapped and leaky modes below it);
    ``node_ratio`` (1.02) ratio between neighbouring node depths;
    ``max_range_step_m`` (50 m) longest step of the phase integral;
    ``near_field_wavelengths`` (1.5) range (in wavelengths) inside which the
    free field and its surface image stand in for the modes.
    """

    name = "adiabatic-modes"

    def __init__(
        self,
        frequencies_per_band: int = 8,
        max_phase_speed_m_s: float = 3000.0,
        node_ratio: float = 1.02,
        max_range_step_m: float = 50.0,
        near_field_wavelengths: float = 1.5,
    ) -> None:
        if frequencies_per_band < 1:
            raise InvalidEnvironmentError("frequencies_per_band must be >= 1")
        if not 1700.0 <= max_phase_speed_m_s <= 20000.0:
            raise InvalidEnvironmentError("max_phase_speed_m_s must be in 1700-20000 m/s")
        if not 1.001 <= node_ratio <= 1.2:
            raise InvalidEnvironmentError("node_ratio must be in 1.001-1.2")
        if not 1.0 <= max_range_step_m <= 1000.0 or not 0.0 <= near_field_wavelengths <= 10.0:
            raise InvalidEnvironmentError(
                "max_range_step_m must be in 1-1000 m and near_field_wavelengths in 0-10"
            )
        self.frequencies_per_band = int(frequencies_per_band)
        self.max_phase_speed_m_s = float(max_phase_speed_m_s)
        self.node_ratio = float(node_ratio)
        self.max_range_step_m = float(max_range_step_m)
        self.near_field_wavelengths = float(near_field_wavelengths)
        self.last_cpu_s = 0.0
        """CPU time (s) of the KRAKENC node runs of the last call (0 when every node was cached)."""

    # ------------------------------------------------------------------ nodes

    def _node_depth(self, j: int) -> float:
        return MIN_NODE_DEPTH_M * self.node_ratio**j

    def _node(
        self,
        env: RadialEnvironment,
        seabed: Seabed,
        j: int,
        f: NDArray[np.float64],
        depths: NDArray[np.float64],
    ) -> _Node:
        key = (
            j, self.node_ratio, self.max_phase_speed_m_s, seabed, tuple(f.tolist()), tuple(depths.tolist()),
            env.ssp_depth_m.tobytes(), env.ssp_speed_m_s.tobytes(),
        )  # fmt: skip
        with _NODES_LOCK:
            node = _NODES.get(key)
            if node is not None:
                _NODES.move_to_end(key)
                return node
        start = process_time()
        node = _solve_node(
            f, self._node_depth(j), seabed, env.ssp_depth_m, env.ssp_speed_m_s, depths,
            self.max_phase_speed_m_s,
        )  # fmt: skip
        self.last_cpu_s += process_time() - start
        with _NODES_LOCK:
            _NODES[key] = node
            while len(_NODES) > NODE_CACHE_SIZE:
                _NODES.popitem(last=False)
        return node

    # ------------------------------------------------------------------ field

    def _fields(
        self, env: RadialEnvironment, f: NDArray[np.float64], r: NDArray[np.float64], z: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """Coherent TL (dB) ``[n_freq, n_depth, n_range]`` inside the radial, no volume absorption."""
        zs = float(env.source_depth_m)
        depths = np.unique(np.concatenate([z, [zs]]))
        iz = np.searchsorted(depths, z)
        i_src = int(np.searchsorted(depths, zs))
        n_step = max(1, int(np.ceil(float(r[-1]) / self.max_range_step_m)))
        grid = np.unique(np.concatenate([np.linspace(0.0, float(r[-1]), n_step + 1), env.range_m, r]))
        grid = grid[grid <= float(r[-1])]
        at_r = np.searchsorted(grid, r)
        h = np.interp(grid, env.range_m, env.depth_m)
        beds = env.seabed_at(grid)
        log_ratio = np.log(self.node_ratio)
        pos = np.log(np.maximum(h, MIN_NODE_DEPTH_M) / MIN_NODE_DEPTH_M) / log_ratio
        j0 = np.floor(pos).astype(int)
        w = (pos - j0)[:, None]
        # points grouped by (seabed, lower node): each group reads two nodes
        bed_ids: dict[Seabed, int] = {}
        bed_index = np.array([bed_ids.setdefault(b, len(bed_ids)) for b in beds])
        bed_list = list(bed_ids)
        out = np.empty((f.size, z.size, r.size))
        c_src = float(env.sound_speed_at(zs))
        for fi, freq in enumerate(f):
            nodes: dict[tuple[int, int], _Node] = {}
            for b, j in set(zip(bed_index.tolist(), j0.tolist(), strict=True)):
                for jj in (j, j + 1):
                    if (b, jj) not in nodes:
                        nodes[(b, jj)] = self._node(env, bed_list[b], jj, f, depths)
            n_mode = max(node.k[fi].size for node in nodes.values())
            k = np.zeros((grid.size, n_mode), complex)
            phi = np.zeros((grid.size, depths.size, n_mode), complex)
            alive = np.zeros((grid.size, n_mode), bool)
            for (b, j), lo in nodes.items():
                sel = (bed_index == b) & (j0 == j)
                if not sel.any():
                    continue
                hi = nodes[(b, j + 1)]
                m = min(lo.k[fi].size, hi.k[fi].size)
                if m == 0:
                    continue
                ww = w[sel]
                k[sel, :m] = (1.0 - ww) * lo.k[fi][None, :m] + ww * hi.k[fi][None, :m]
                phi[sel, :, :m] = (1.0 - ww[:, :, None]) * lo.phi[fi][None, :, :m] + ww[:, :, None] * hi.phi[
                    fi
                ][None, :, :m]
                alive[sel, :m] = True
            alive = np.logical_and.accumulate(alive, axis=0)  # a mode lost once stays lost
            k = np.where(alive, k, 0.0)
            dr = np.diff(grid)[:, None]
            phase = np.concatenate([np.zeros((1, n_mode)), np.cumsum(0.5 * (k[1:] + k[:-1]) * dr, axis=0)])
            rr = grid[at_r]
            kbar = phase[at_r] / rr[:, None]
            with np.errstate(divide="ignore", invalid="ignore"):
                amp = np.where(alive[at_r], np.exp(-1j * phase[at_r]) / np.sqrt(kbar), 0.0)  # [n_r, mode]
            src = phi[0, i_src]  # [mode]
            p = np.einsum("m,rzm,rm->zr", src, phi[at_r][:, iz, :], amp)
            p *= 4.0 * np.pi / np.sqrt(8.0 * np.pi * rr)[None, :]
            with np.errstate(divide="ignore"):
                tl = -20.0 * np.log10(np.abs(p))
            lam = c_src / float(freq)
            near = r < self.near_field_wavelengths * lam
            if near.any():
                kw = 2.0 * np.pi * float(freq) / c_src
                d1 = np.hypot(r[near][None, :], z[:, None] - zs)
                d2 = np.hypot(r[near][None, :], z[:, None] + zs)
                image = np.abs(np.exp(1j * kw * d1) / d1 - np.exp(1j * kw * d2) / d2)
                with np.errstate(divide="ignore"):
                    tl[:, near] = -20.0 * np.log10(image)
            out[fi] = tl
        return out

    # ------------------------------------------------------------------ interface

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
        """Coherent TL (dB) ``[n_freq, n_depth, n_range]``; NaN off-water and beyond the radial.

        ``volume_absorption`` adds Francois-Garrison ``alpha(f)`` times the
        horizontal range. Only ``mode="coherent"`` (a modal sum is coherent).
        """
        f, r, z = as_request(frequencies_hz, ranges_m, depths_m)
        if mode != "coherent":
            raise InvalidEnvironmentError(
                f"adiabatic-modes computes the coherent field; mode {mode!r} is a ray notion (use "
                "'coherent', or band_transmission_loss with 'coherent'/'image' for band averages)"
            )
        for _, bed in env.seabed_segments or ((0.0, env.seabed),):
            if bed.shear_speed_m_s > 0.0:
                raise InvalidEnvironmentError("adiabatic-modes takes fluid seabeds only (shear speed 0)")
        self.last_cpu_s = 0.0
        out = np.full((f.size, z.size, r.size), np.nan)
        inside = r <= env.max_range_m
        if not inside.any():
            return out
        r_in = r[inside]
        tl = self._fields(env, f, r_in, z)
        if volume_absorption:
            tl = tl + radial_absorption_db(env, f, f, r_in, "francois-garrison")[:, None, :]
        out[:, :, inside] = np.where(env.water_mask(r_in, z)[None], tl, np.nan)
        return out

    def describe(self) -> dict[str, Any]:
        """The model's options (JSON-ready)."""
        return {
            "frequencies_per_band": self.frequencies_per_band,
            "max_phase_speed_m_s": self.max_phase_speed_m_s,
            "node_ratio": self.node_ratio,
            "max_range_step_m": self.max_range_step_m,
            "near_field_wavelengths": self.near_field_wavelengths,
        }
