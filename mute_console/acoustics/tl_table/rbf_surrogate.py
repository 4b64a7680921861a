"""The MUTE-DSS paper's TL surrogate: PCA over bands + Gaussian RBF interpolation in 5-D.

:class:`PaperRBFSurrogate` (name ``"paper-pca-rbf"``) reproduces the paper's
recipe over our precomputed table, as a baseline for the default
:class:`~mute_console.acoustics.tl_table.surrogate.GriddedSurrogate`:

1. **Training points.** Every table grid cell with water: inputs source
   (lat, lon), receiver (lat, lon, depth) at (source, bearing, range,
   depth); target the band TL vector. Cells with zero field (+inf) in any
   band are left out too (they take the cap only if fewer than two cells
   remain): a 200 dB cap beside 70 dB water values made the Gaussian RBF
   overshoot by tens of dB everywhere. TL is clipped to the cap (``max(200 dB, largest finite TL)``, as in
   :class:`GriddedSurrogate`). No-water cells (below the seabed, beyond a
   radial's end: NaN in the table) are *not* training points: a smooth RBF
   cannot represent the land step, and the paper trains on water receivers.
2. **Scaling.** Latitudes/longitudes become km on a local equirectangular
   projection around the table's mean source position; depth is divided by
   ``depth_scale_m`` (default 25 m per unit, so the 1-100 m depth span is
   about 4 units, comparable with the ~3 km source spacing and few-km
   structure of TL in range).
3. **PCA over bands.** The band TL vectors (centred) are reduced to
   ``min(10, n_band, n_points)`` principal components.
4. **k-means subsampling.** When there are more than ``max_centres`` (3000)
   training points, they are clustered (scikit-learn ``MiniBatchKMeans`` on at
   most ``max_kmeans_points`` random points, in the scaled input space) into
   ``max_centres`` clusters and the training point nearest to each centroid is
   kept as an RBF centre (real samples, not averaged ones), which bounds the
   dense linear system to ``max_centres`` unknowns per component.
5. **RBF per component.** One Gaussian RBF interpolant per principal
   component, ``s_c(x) = sum_j w_cj exp(-(epsilon |x - x_j|)^2)`` (no
   polynomial tail: the Gaussian kernel matrix is positive definite, and the
   PCA mean is the value far from every centre). All components share the
   centres and ``epsilon``, so one Cholesky factorisation of the kernel
   matrix solves every component's system (identical to fitting them one by
   one). Written with numpy/scipy.linalg rather than
   ``scipy.interpolate.RBFInterpolator``: the same interpolant, but that
   class took 17 s to fit and 4 s per 20 000 queries at 2 800 centres here
   (scipy 1.18) against 4.5 s (including decoding and k-means) and 0.7 s; a slow baseline would
   flatter the throughput comparison. **epsilon**: the kernel is ``exp(-(epsilon r)^2)``; we use
   ``epsilon = 1 / (epsilon_factor * h)`` with ``h`` the mean distance from a
   centre to its nearest other centre (scaled units) and
   ``epsilon_factor = 1``: the kernel falls to 1/e at about one centre
   spacing. On the test table (analytic model, 4 900 water cells, errors at
   every grid node beyond 100 m) factor 1 gave median/p95 |error| 4.1/15.9 dB
   with 200 centres and 2.9/53 dB with 1 000, against 10.5/57 and 3.1/78 dB for
   factor 2 (flatter kernels: ill-conditioned, overshooting between centres)
   and 5.2/11.5 and 5.1/28 dB for factor 0.5 (too narrow to interpolate). A tiny
   ``smoothing`` (1e-2 on the kernel diagonal, a light ridge) keeps the solve stable when
   centres nearly coincide. On the real Haro Strait Bellhop table an exact fit (1e-6) overshot
   to 0-150 dB between centres (broadband median |error| 32 dB); 1e-2 gave 11 dB, and 1 or a
   narrower kernel changed little, so the baseline is this regularised one.
6. **Query.** Scale the pair, evaluate the RBFs (chunks of ``chunk`` pairs), add the PCA mean back and
   clip to ``[0, cap]``.

The geometry of land is therefore not represented (sound "passes through"
land); that and the few thousand centres for a 100 km x 300 km domain are
what the gridded surrogate improves on (``mute tl validate`` measures both).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import LinAlgError, cho_factor, cho_solve
from scipy.spatial import cKDTree
from scipy.spatial.distance import cdist

from mute_console.acoustics.bands import BandSet
from mute_console.acoustics.pairs import broadcast_pairs
from mute_console.acoustics.tl_table.store import TLTable
from mute_console.acoustics.tl_table.surrogate import DEFAULT_CAP_DB
from mute_console.data.geo import utm_to_latlon
from mute_console.errors import MuteError

KM_PER_DEG_LAT = 111.32
"""km per degree of latitude (and of longitude at the equator) for the local projection."""

DEFAULT_N_COMPONENTS = 10
DEFAULT_MAX_CENTRES = 3000


class PaperRBFSurrogate:
    """Band TL from PCA over bands + one Gaussian RBF per component over 5-D (see module doc).

    ``table``: a loaded :class:`TLTable` (decoded source by source, then its file handle is
    closed). ``n_components``: PCA components (at most the number of bands); ``max_centres``:
    RBF centres (k-means above it); ``depth_scale_m``: metres of depth per scaled unit;
    ``epsilon``: Gaussian shape parameter (None: ``1 / (epsilon_factor * mean NN spacing)``);
    ``seed``: k-means and subsampling seed.
    """

    name = "paper-pca-rbf"

    def __init__(
        self,
        table: TLTable,
        *,
        n_components: int = DEFAULT_N_COMPONENTS,
        max_centres: int = DEFAULT_MAX_CENTRES,
        max_kmeans_points: int = 200_000,
        depth_scale_m: float = 25.0,
        epsilon: float | None = None,
        epsilon_factor: float = 1.0,
        smoothing: float = 1e-2,
        cap_db: float | None = None,
        seed: int = 0,
        chunk: int = 4096,
    ) -> None:
        use = np.flatnonzero(table.ok)
        if use.size == 0:
            raise MuteError(f"TL table {table.path} has no usable (non-failed) source")
        self.bands: BandSet = table.bands
        self.depth_scale_m = float(depth_scale_m)
        src_xy = table.source_xy[use]
        lat0, lon0 = (float(np.mean(v)) for v in utm_to_latlon(src_xy[:, 0], src_xy[:, 1]))
        self._lat0, self._lon0 = lat0, lon0
        self._km_per_deg_lon = KM_PER_DEG_LAT * np.cos(np.radians(lat0))

        inputs, targets, max_finite = self._training_points(table, use)
        if inputs.shape[0] < 2:
            raise MuteError(f"TL table {table.path} has too few water cells to fit an RBF surrogate")
        self.cap_db = float(max(DEFAULT_CAP_DB, max_finite) if cap_db is None else cap_db)
        heard = np.all(np.isfinite(targets), axis=1)  # zero-field cells would put the cap into the fit
        if heard.sum() >= 2:
            inputs, targets = inputs[heard], targets[heard]
        targets = np.minimum(np.where(np.isposinf(targets), self.cap_db, targets), self.cap_db)
        self.n_training = int(inputs.shape[0])

        # PCA over bands (SVD of the centred targets).
        n_band = targets.shape[1]
        self.n_components = int(max(1, min(n_components, n_band, inputs.shape[0])))
        self._mean = targets.mean(axis=0)
        _, sing, vt = np.linalg.svd(targets - self._mean, full_matrices=False)
        self._basis = vt[: self.n_components]  # [component, band]
        var = sing**2
        self.explained_variance_ratio = float(var[: self.n_components].sum() / max(var.sum(), 1e-300))
        scores = (targets - self._mean) @ self._basis.T

        # k-means subsampling of the centres.
        keep = self._centres(inputs, int(max_centres), int(max_kmeans_points), seed)
        centres, values = inputs[keep], scores[keep]
        self.n_centres = int(centres.shape[0])
        if epsilon is None:
            dist, _ = cKDTree(centres).query(centres, k=2)
            nn = dist[:, 1]
            h = float(np.mean(nn[nn > 0])) if np.any(nn > 0) else 1.0
            epsilon = 1.0 / (epsilon_factor * h)
        self.epsilon = float(epsilon)
        self.centres = centres
        """The RBF centres in the scaled input space ``[n_centres, 5]`` (see :meth:`scale`)."""
        self._weights = _fit_gaussian(centres, values, self.epsilon, smoothing)
        self.chunk = int(chunk)

    # ----------------------------------------------------------- training
    def _training_points(
        self, table: TLTable, use: NDArray[np.int64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
        bearings = np.radians(np.asarray(table.bearings_deg, float))
        ranges = np.asarray(table.ranges_m, float)
        depths = np.asarray(table.depths_m, float)
        xs, ys, rxs, rys, zs, tls = [], [], [], [], [], []
        max_finite = -np.inf
        try:
            for i in use:
                tl = table.tl_db(int(i)).transpose(0, 2, 3, 1)  # [bearing, depth, range, band]
                water = ~np.any(np.isnan(tl), axis=-1)
                finite = np.isfinite(tl)
                if finite.any():
                    max_finite = max(max_finite, float(tl[finite].max()))
                jb, jz, jr = np.nonzero(water)
                sx, sy = table.source_xy[i]
                xs.append(np.full(jb.size, sx))
                ys.append(np.full(jb.size, sy))
                rxs.append(sx + ranges[jr] * np.sin(bearings[jb]))
                rys.append(sy + ranges[jr] * np.cos(bearings[jb]))
                zs.append(depths[jz])
                tls.append(tl[jb, jz, jr].astype(float))
        finally:
            table.close()
        inputs = self.scale(
            np.stack([np.concatenate(xs), np.concatenate(ys)], axis=-1),
            np.stack([np.concatenate(rxs), np.concatenate(rys)], axis=-1),
            np.concatenate(zs),
        )
        return inputs, np.concatenate(tls), max_finite

    @staticmethod
    def _centres(
        inputs: NDArray[np.float64], max_centres: int, max_points: int, seed: int
    ) -> NDArray[np.int64]:
        n = inputs.shape[0]
        if n <= max_centres:
            return np.arange(n)
        from sklearn.cluster import MiniBatchKMeans

        rng = np.random.default_rng(seed)
        sample = rng.choice(n, size=min(n, max_points), replace=False) if n > max_points else np.arange(n)
        km = MiniBatchKMeans(
            n_clusters=max_centres, random_state=seed, n_init=1, batch_size=4096, max_iter=50
        ).fit(inputs[sample])
        # the training point nearest to each centroid (unique: duplicates collapse)
        _, nearest = cKDTree(inputs[sample]).query(km.cluster_centers_, k=1)
        return np.unique(sample[np.asarray(nearest, dtype=np.int64)])

    # ------------------------------------------------------------- inputs
    def scale(
        self, source_xy: ArrayLike, receiver_xy: ArrayLike, receiver_depth_m: ArrayLike
    ) -> NDArray[np.float64]:
        """Flat pair arrays -> the scaled 5-D inputs ``[n, 5]`` (km, km, km, km, depth units)."""
        src = np.asarray(source_xy, dtype=float).reshape(-1, 2)
        rcv = np.asarray(receiver_xy, dtype=float).reshape(-1, 2)
        z = np.asarray(receiver_depth_m, dtype=float).reshape(-1)
        slat, slon = utm_to_latlon(src[:, 0], src[:, 1])
        rlat, rlon = utm_to_latlon(rcv[:, 0], rcv[:, 1])
        return np.stack(
            [
                (np.asarray(slat) - self._lat0) * KM_PER_DEG_LAT,
                (np.asarray(slon) - self._lon0) * self._km_per_deg_lon,
                (np.asarray(rlat) - self._lat0) * KM_PER_DEG_LAT,
                (np.asarray(rlon) - self._lon0) * self._km_per_deg_lon,
                z / self.depth_scale_m,
            ],
            axis=-1,
        )

    # --------------------------------------------------------- the field
    def tl_db(
        self, source_xy: ArrayLike, receiver_xy: ArrayLike, receiver_depth_m: ArrayLike
    ) -> NDArray[np.float64]:
        """TL (dB) ``[..., n_band]`` for ships at ``source_xy`` and receivers at ``receiver_xy``/depth."""
        src, rcv, z, shape = broadcast_pairs(source_xy, receiver_xy, receiver_depth_m)
        x = self.scale(src, rcv, z)
        scores = np.empty((x.shape[0], self.n_components))
        for a in range(0, x.shape[0], self.chunk):
            sl = slice(a, a + self.chunk)
            scores[sl] = _gaussian(x[sl], self.centres, self.epsilon) @ self._weights
        tl = scores @ self._basis + self._mean
        return np.clip(tl, 0.0, self.cap_db).reshape((*shape, self.bands.index.size))


def _gaussian(a: NDArray[np.float64], b: NDArray[np.float64], epsilon: float) -> NDArray[np.float64]:
    """Gaussian kernel matrix ``exp(-(epsilon |a_i - b_j|)^2)``."""
    d2 = cdist(a, b, "sqeuclidean")
    d2 *= -(epsilon**2)
    return np.exp(d2, out=d2)


def _fit_gaussian(
    centres: NDArray[np.float64], values: NDArray[np.float64], epsilon: float, smoothing: float
) -> NDArray[np.float64]:
    """Weights ``[centre, component]`` of the Gaussian RBF interpolants (Cholesky of K + smoothing I).

    The Gaussian kernel matrix is positive definite, so no polynomial tail is needed; the
    smoothing grows tenfold (up to 1) if the factorisation fails on a near-singular matrix.
    """
    k = _gaussian(centres, centres, epsilon)
    lam = max(smoothing, 0.0)
    while True:
        try:
            factor = cho_factor(k + lam * np.eye(k.shape[0]), lower=True, check_finite=False)
            return np.asarray(cho_solve(factor, values, check_finite=False))
        except LinAlgError:
            if lam >= 1.0:
                raise
            lam = max(10.0 * lam, 1e-10)
