"""Broadcasting (ship, receiver, depth) pair arrays: the common first step of every TL field's query.

A leaf module (numpy only), shared by :mod:`~mute_console.acoustics.tl_field` and the
table surrogates in :mod:`~mute_console.acoustics.tl_table`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mute_console.errors import MuteError


def broadcast_pairs(
    source_xy: ArrayLike, receiver_xy: ArrayLike, receiver_depth_m: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], tuple[int, ...]]:
    """Flatten broadcast (ship, receiver, depth) pairs: ``(src (n, 2), rcv (n, 2), z (n,), shape)``.

    ``shape`` is the common pair shape, for reshaping results to ``(*shape, n_band)``.
    """
    src = np.asarray(source_xy, dtype=float)
    rcv = np.asarray(receiver_xy, dtype=float)
    z = np.asarray(receiver_depth_m, dtype=float)
    if src.shape[-1:] != (2,) or rcv.shape[-1:] != (2,):
        raise MuteError("source_xy and receiver_xy need a trailing axis of 2 (x, y)")
    shape = np.broadcast_shapes(src.shape[:-1], rcv.shape[:-1], z.shape)
    return (
        np.broadcast_to(src, (*shape, 2)).reshape(-1, 2),
        np.broadcast_to(rcv, (*shape, 2)).reshape(-1, 2),
        np.broadcast_to(z, shape).reshape(-1),
        shape,
    )
