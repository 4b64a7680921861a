"""One generic conversion between message dicts (ROS 2 field layout) and rclpy message objects.

The topic builders of :mod:`mute_console.sim.messages` return plain dicts laid
out like the ROS 2 message (``{"header": {"stamp": {"sec": .., "nanosec": ..},
"frame_id": ..}, ...}``); the MCAP recorder serialises those dicts to CDR and
the bridge turns the same dicts into rclpy messages here, so the live topics
and the recording carry the same content. Missing fields keep the message's
defaults; an unknown field raises ``KeyError`` (a builder bug, not user input).

Speed: each message class gets a compiled plan (one converter per field) on
first use, and a message starts as a shallow copy of a default instance, so a
conversion is one attribute write per given field. Nested messages the dict
leaves out are shared with that default instance: treat them as read-only
(publish the message, do not edit it in place).
"""

from __future__ import annotations

import array
import copy
import importlib
import re
from collections.abc import Callable, Mapping
from functools import cache
from typing import Any

import numpy as np

_SEQUENCE = re.compile(r"^sequence<([^,>]+)(?:,\s*\d+)?>$")
_ARRAY = re.compile(r"^(.+)\[(\d+)\]$")
_FLOAT_TYPES = {"double": "d", "float": "f"}
_INT_TYPES = frozenset(
    ["int8", "uint8", "int16", "uint16", "int32", "uint32", "int64", "uint64", "octet", "byte", "char"]
)

Converter = Callable[[Any], Any]


@cache
def message_class(type_name: str) -> type:
    """The rclpy class of ``pkg/msg/Name`` (or ``pkg/Name``, as in field types)."""
    parts = type_name.split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3:
        raise ValueError(f"not a ROS 2 type name: {type_name!r}")
    pkg, kind, name = parts
    return getattr(importlib.import_module(f"{pkg}.{kind}"), name)


def to_message(type_name: str, data: Mapping[str, Any]) -> Any:
    """An rclpy message of ``type_name`` filled from the dict ``data`` (nested dicts, lists, arrays)."""
    return _builder(message_class(type_name))(data)


@cache
def _fields(cls: type[Any]) -> dict[str, str]:
    return dict(cls.get_fields_and_field_types())


@cache
def _builder(cls: type) -> Converter:
    """A function dict -> message of ``cls``, with one precompiled converter per field."""
    plan: dict[str, Converter] = {}
    for name, field_type in _fields(cls).items():
        plan[name] = _converter(field_type)

    prototype = cls()

    def build(data: Mapping[str, Any]) -> Any:
        msg = copy.copy(prototype)  # 4x faster than cls() for deep types such as Marker
        for name, value in data.items():
            setattr(msg, name, plan[name](value))  # KeyError names an unknown field
        return msg

    return build


def _converter(field_type: str) -> Converter:
    """How to turn a dict value into the value rclpy stores for a field of ``field_type``."""
    seq = _SEQUENCE.match(field_type)
    arr = None if seq else _ARRAY.match(field_type)
    element = seq.group(1) if seq else arr.group(1) if arr else None
    if element is None:
        if "/" in field_type:
            return lambda v: _builder(message_class(field_type))(v)
        return _scalar(field_type)
    if "/" in element:
        return lambda v: [_builder(message_class(element))(x) for x in v]
    if element in _FLOAT_TYPES:
        code = _FLOAT_TYPES[element]
        if seq:  # rclpy stores float sequences as array.array
            return lambda v: array.array(code, np.asarray(v, dtype=float).ravel())
        dtype = np.float64 if code == "d" else np.float32
        return lambda v: np.asarray(v, dtype=dtype)
    if element in _INT_TYPES:
        return lambda v: v if isinstance(v, bytes | bytearray) else [int(x) for x in v]
    scalar = _scalar(element)
    return lambda v: [scalar(x) for x in v]


def _scalar(field_type: str) -> Converter:
    if field_type in _FLOAT_TYPES:
        return float
    if field_type in ("string", "wstring"):
        return str
    if field_type == "boolean":
        return bool
    return int


def to_dict(msg: Any) -> dict[str, Any]:
    """The dict (ROS 2 field layout) of an rclpy message: the inverse of :func:`to_message`."""
    out: dict[str, Any] = {}
    msg_type: type = type(msg)
    for name, field_type in _fields(msg_type).items():
        value = getattr(msg, name)
        seq = _SEQUENCE.match(field_type) or _ARRAY.match(field_type)
        if seq is not None:
            if "/" in seq.group(1):
                out[name] = [to_dict(v) for v in value]
            elif isinstance(value, np.ndarray | array.array):
                out[name] = np.asarray(value).tolist()
            else:
                out[name] = list(value)
        elif "/" in field_type:
            out[name] = to_dict(value)
        else:
            out[name] = value
    return out
