"""Whale ids as outputs, recordings and the console name whales: ``W1``, ``W2``, ... in track order."""

from __future__ import annotations

from collections.abc import Iterable


def whale_id(index: int) -> str:
    """The id of the whale at 0-based ``index``: ``"W{index + 1}"``."""
    return f"W{index + 1}"


def whale_ids(n: int) -> tuple[str, ...]:
    """The ids of ``n`` whales, ``("W1", ..., "Wn")``."""
    return tuple(whale_id(i) for i in range(n))


def by_whale_id(values: Iterable[float]) -> dict[str, float]:
    """``values`` (one per whale, in track order) keyed by whale id: ``{"W1": v0, ...}``."""
    return {whale_id(i): float(v) for i, v in enumerate(values)}
