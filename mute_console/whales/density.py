"""SRKW density model: a Gaussian kernel density estimate of the cleaned sightings (UTM 10N m).

* Data: the cleaned CWR sighting points (begin and end positions of each kept
  encounter, :mod:`mute_console.data.sightings`), equally weighted.
* Kernel: isotropic Gaussian in UTM metres (scikit-learn ``KernelDensity``).
* Bandwidth: chosen by ``GridSearchCV`` over a log grid (default 20 values,
  1-20 km), maximising the mean held-out log-density per point. The folds are
  grouped by encounter (``GroupKFold``), so the begin and end point of one
  encounter never sit on both sides of a split (they are often a few hundred
  metres apart and would favour a too-small bandwidth).
* Sampling: pick a sighting uniformly, add Gaussian noise of the bandwidth
  (exactly the KDE), reject points that are not valid whale water (land, off
  the grid, too shallow; :class:`~mute_console.whales.habitat.Habitat`), in
  bounded batches. The accepted points follow the KDE truncated to the sea.

The fit is kept in memory per process (keyed by a hash of the sightings and the
CV settings) and the chosen bandwidth and CV scores are stored in the cache
folder under that hash, so later processes skip the cross-validation.
"""

from __future__ import annotations

import hashlib
import json
import logging
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mute_console.data.sightings import Sightings
from mute_console.errors import MuteError
from mute_console.paths import cache_dir

if TYPE_CHECKING:  # scikit-learn loads in seconds: imported where a density is fitted
    from sklearn.neighbors import KernelDensity

log = logging.getLogger(__name__)

FIT_VERSION = 1
"""Bump when the fitting procedure changes, so cached bandwidths are recomputed."""

DEFAULT_BANDWIDTHS_M: tuple[float, ...] = tuple(float(b) for b in np.geomspace(1_000.0, 20_000.0, 20))
"""Candidate bandwidths (m): 20 log-spaced values from 1 to 20 km."""

DEFAULT_FOLDS = 5
LN_M2_PER_KM2 = float(np.log(1e6))
"""Add to a log-density per m^2 to get it per km^2."""

MAX_SAMPLE_ROUNDS = 50
"""Rejection-sampling batches before giving up."""


def _mean_log_density(estimator: KernelDensity, X: NDArray[np.float64], y: object = None) -> float:
    """CV score: mean log-density per held-out point (ln m^-2)."""
    return float(estimator.score(X) / len(X))


@dataclass
class WhaleDensity:
    """A fitted sightings KDE: bandwidth, CV diagnostics, log-density and sampling."""

    bandwidth_m: float
    cv_score: float
    """Mean held-out log-density per sighting at the chosen bandwidth (ln m^-2)."""
    bandwidths_m: NDArray[np.float64]
    cv_scores: NDArray[np.float64]
    """Mean held-out log-density (ln m^-2) for every candidate bandwidth."""
    n_folds: int
    points_xy: NDArray[np.float64]
    """The sighting points (UTM m), (n, 2)."""
    key: str
    from_cache: bool = False
    _kde: KernelDensity = field(init=False, repr=False)
    _origin: NDArray[np.float64] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        from sklearn.neighbors import KernelDensity

        self._origin = self.points_xy.mean(axis=0)
        self._kde = KernelDensity(kernel="gaussian", bandwidth=self.bandwidth_m).fit(
            self.points_xy - self._origin
        )

    @property
    def n_points(self) -> int:
        """Number of sighting points."""
        return int(self.points_xy.shape[0])

    def log_density_xy(self, x: ArrayLike, y: ArrayLike) -> NDArray[np.float64]:
        """Log-density (ln m^-2) of the untruncated KDE at UTM point(s) (m)."""
        xa, ya = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float))
        pts = np.column_stack([xa.ravel(), ya.ravel()]) - self._origin
        return self._kde.score_samples(pts).reshape(xa.shape)

    def sample_xy(
        self,
        n: int,
        rng: np.random.Generator,
        accept: Callable[[NDArray[np.float64], NDArray[np.float64]], NDArray[np.bool_]],
        max_rounds: int = MAX_SAMPLE_ROUNDS,
        allow_fewer: bool = False,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``n`` KDE points (UTM m) for which ``accept(x, y)`` holds, by batched rejection.

        If ``max_rounds`` batches do not yield ``n`` points: the points found when
        ``allow_fewer``, else :class:`MuteError`.
        """
        if n < 1:
            raise MuteError(f"number of whales must be at least 1, got {n}")
        xs: list[NDArray[np.float64]] = []
        ys: list[NDArray[np.float64]] = []
        have = drawn = 0
        for _ in range(max_rounds):
            batch = max(2 * (n - have), 64)
            k = rng.integers(0, self.n_points, batch)
            pts = self.points_xy[k] + self.bandwidth_m * rng.standard_normal((batch, 2))
            ok = accept(pts[:, 0], pts[:, 1])
            drawn += batch
            xs.append(pts[ok, 0])
            ys.append(pts[ok, 1])
            have += int(ok.sum())
            if have >= n:
                return np.concatenate(xs)[:n], np.concatenate(ys)[:n]
        if allow_fewer:
            return np.concatenate(xs), np.concatenate(ys)
        rate = have / max(drawn, 1)
        raise MuteError(
            f"could place only {have} of {n} whales in water after {drawn} KDE draws "
            f"(acceptance {100 * rate:.1f} %); check the sightings, the grid and the minimum seabed depth"
        )

    def summary(self) -> dict[str, Any]:
        """Bandwidth and CV diagnostics (for JSON output)."""
        return {
            "kernel": "gaussian",
            "bandwidth_m": self.bandwidth_m,
            "cv_mean_log_density_per_m2": self.cv_score,
            "cv_mean_log_density_per_km2": self.cv_score + LN_M2_PER_KM2,
            "cv_folds": self.n_folds,
            "cv_grouping": "encounter",
            "bandwidth_grid_m": [float(self.bandwidths_m[0]), float(self.bandwidths_m[-1])],
            "n_bandwidths": int(self.bandwidths_m.size),
            "n_sightings": self.n_points,
            "from_cache": self.from_cache,
        }


def _fit_key(sightings: Sightings, bandwidths: NDArray[np.float64], n_folds: int) -> str:
    h = hashlib.sha256()
    h.update(f"v{FIT_VERSION};folds={n_folds};".encode())
    for arr in (sightings.x, sightings.y, sightings.encounter, bandwidths):
        h.update(np.ascontiguousarray(arr).tobytes())
    return h.hexdigest()[:16]


def _cache_path(key: str) -> Path:
    return cache_dir() / f"whale_kde_{key}.json"


def _read_cache(path: Path, bandwidths: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]] | None:
    try:
        doc = json.loads(path.read_text())
        scores = np.asarray(doc["cv_scores"], dtype=float)
        bw = float(doc["bandwidth_m"])
    except (OSError, ValueError, KeyError, TypeError):
        return None
    if scores.shape != bandwidths.shape or not np.isfinite(bw):
        return None
    return bw, scores


def _cross_validate(
    xy: NDArray[np.float64], groups: NDArray[np.int64], bandwidths: NDArray[np.float64], n_folds: int
) -> tuple[float, NDArray[np.float64]]:
    from sklearn.model_selection import GridSearchCV, GroupKFold
    from sklearn.neighbors import KernelDensity

    search = GridSearchCV(
        KernelDensity(kernel="gaussian"),
        {"bandwidth": bandwidths},
        cv=GroupKFold(n_splits=n_folds),
        scoring=_mean_log_density,
    )
    search.fit(xy - xy.mean(axis=0), groups=groups)
    return float(search.best_params_["bandwidth"]), np.asarray(search.cv_results_["mean_test_score"], float)


_FITS: dict[str, WhaleDensity] = {}


def clear_density_cache() -> None:
    """Forget the in-process fits (files in the cache folder stay)."""
    _FITS.clear()


def fit_whale_density(
    sightings: Sightings,
    bandwidths_m: ArrayLike = DEFAULT_BANDWIDTHS_M,
    n_folds: int = DEFAULT_FOLDS,
    use_file_cache: bool = True,
) -> WhaleDensity:
    """The sightings KDE with a cross-validated bandwidth (m); fitted once per process and data."""
    bw = np.asarray(bandwidths_m, dtype=float)
    if bw.ndim != 1 or bw.size < 2 or np.any(bw <= 0) or np.any(np.diff(bw) <= 0):
        raise MuteError("KDE bandwidth grid must be at least two increasing positive values (m)")
    n_groups = int(np.unique(sightings.encounter).size)
    if n_groups < n_folds or n_folds < 2:
        raise MuteError(f"need at least {max(n_folds, 2)} sighting encounters to fit the KDE, got {n_groups}")
    key = _fit_key(sightings, bw, n_folds)
    if key in _FITS:
        return _FITS[key]
    xy = np.column_stack([sightings.x, sightings.y]).astype(float)
    cached = _read_cache(_cache_path(key), bw) if use_file_cache else None
    if cached is not None:
        best, scores = cached
        from_cache = True
    else:
        best, scores = _cross_validate(xy, sightings.encounter, bw, n_folds)
        from_cache = False
        try:
            _cache_path(key).write_text(
                json.dumps({"bandwidth_m": best, "bandwidths_m": bw.tolist(), "cv_scores": scores.tolist()})
            )
        except OSError as exc:  # a read-only cache only costs the CV next time
            log.warning("cannot write the KDE cache: %s", exc)
    i = int(np.argmin(np.abs(bw - best)))
    density = WhaleDensity(
        bandwidth_m=best,
        cv_score=float(scores[i]),
        bandwidths_m=bw,
        cv_scores=scores,
        n_folds=n_folds,
        points_xy=xy,
        key=key,
        from_cache=from_cache,
    )
    log.info("whale KDE: bandwidth %.0f m (CV %.3f ln m^-2)", best, density.cv_score)
    _FITS[key] = density
    return density
