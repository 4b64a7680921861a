"""Fast ROS 2 CDR encoding of message dicts, compiled from ``ros2msg`` schemas.

The recorder writes a dozen messages per simulation step; the generic
encoder of ``mcap-ros2-support`` walks each message definition field by
field for every message and costs as much as a simulation step. This module
parses the same ``ros2msg`` schema text with the same vendored ``rosidl``
parser and compiles, once per type, a Python function that writes the
little-endian CDR (XCDR1, encapsulation ``00 01 00 00``, alignment relative to
the end of the 4-byte header) straight into a ``bytearray``. Output is byte
for byte that of ``mcap_ros2`` (a test checks every twin topic) and rclpy
reads it. Missing fields take their default (the ``.msg`` default or zero /
empty), as in ``mcap_ros2``; wide strings are not supported (no twin topic
uses them).
"""

from __future__ import annotations

import re
import struct
from collections.abc import Callable
from typing import Any

_HEADER = b"\x00\x01\x00\x00"
_SEPARATOR = re.compile(r"^={3,}$", re.MULTILINE)
_MSG_LINE = re.compile(r"^MSG:\s+(\S+)$", re.MULTILINE)

# primitive -> (struct code, size, coercion)
_PRIMITIVES: dict[str, tuple[str, int, str]] = {
    "bool": ("B", 1, "int(bool({}))"),
    "byte": ("B", 1, "int({})"),
    "char": ("b", 1, "int({})"),
    "int8": ("b", 1, "int({})"),
    "uint8": ("B", 1, "int({})"),
    "int16": ("h", 2, "int({})"),
    "uint16": ("H", 2, "int({})"),
    "int32": ("i", 4, "int({})"),
    "uint32": ("I", 4, "int({})"),
    "int64": ("q", 8, "int({})"),
    "uint64": ("Q", 8, "int({})"),
    "float32": ("f", 4, "float({})"),
    "float64": ("d", 8, "float({})"),
}


def _split_schema(schema_name: str, text: str) -> dict[str, Any]:
    """The parsed message specifications of a concatenated ``ros2msg`` schema, by ``pkg/Type``."""
    from mcap_ros2._vendor.rosidl_adapter.parser import parse_message_string

    specs: dict[str, Any] = {}
    text = "\n".join(line for line in text.splitlines() if line.strip())
    name = schema_name
    for block in _SEPARATOR.split(text):
        block = block.strip()
        match = _MSG_LINE.search(block)
        if match:
            name = match.group(1)
            block = _MSG_LINE.sub("", block)
        parts = name.split("/")
        pkg, msg = parts[0], parts[-1]
        specs[f"{pkg}/{msg}"] = parse_message_string(pkg, msg, block)
    return specs


def _default_literal(field: Any) -> str:
    t = field.type
    if field.default_value is not None:
        return repr(field.default_value)
    if t.is_array:
        return "()"
    if t.type in ("string", "wstring"):
        return "''"
    if t.type in ("float32", "float64"):
        return "0.0"
    if t.type == "bool":
        return "False"
    return "0"


class _Compiler:
    def __init__(self, specs: dict[str, Any]) -> None:
        self.specs = specs
        self.sources: dict[str, str] = {}

    @staticmethod
    def fn_name(key: str) -> str:
        return "_enc_" + key.replace("/", "__")

    def compile(self, key: str) -> None:
        if key in self.sources:
            return
        self.sources[key] = ""  # guard against recursion
        spec = self.specs.get(key)
        if spec is None:
            raise ValueError(f"message definition {key} missing from the schema")
        lines = [f"def {self.fn_name(key)}(b, m):", "    g = m.get"]
        if not spec.fields:
            lines.append("    b.append(0)")
        for field in spec.fields:
            lines += ["    " + line for line in self.field_lines(field)]
        self.sources[key] = "\n".join(lines) + "\n"

    def field_lines(self, field: Any) -> list[str]:
        t = field.type
        get = f"g({field.name!r})"
        default = _default_literal(field)
        value = f"(v if (v := {get}) is not None else {default})"
        out: list[str] = []
        if not t.is_primitive_type():
            key = f"{t.pkg_name}/{t.type}"
            self.compile(key)
            fn = self.fn_name(key)
            if not t.is_array:
                return [f"{fn}(b, {get} or {{}})"]
            out.append(f"a = list({get} or ())")
            if t.is_fixed_size_array():
                out.append(f"a = (a + [{{}}] * {t.array_size})[:{t.array_size}]")
            else:
                if t.is_upper_bound:
                    out.append(f"a = a[:{t.array_size}]")
                out += ["b += _pad(b, 4)", "b += _u32(len(a))"]
            out += ["for x in a:", f"    {fn}(b, x)"]
            return out
        if t.type in ("string", "wstring"):
            if t.type == "wstring":
                raise NotImplementedError("wstring fields are not supported")
            if not t.is_array:
                return [f"_str(b, str({value}))"]
            out.append(f"a = list({get} or ())")
            if t.is_fixed_size_array():
                out.append(f"a = (a + [''] * {t.array_size})[:{t.array_size}]")
            else:
                if t.is_upper_bound:
                    out.append(f"a = a[:{t.array_size}]")
                out += ["b += _pad(b, 4)", "b += _u32(len(a))"]
            out += ["for x in a:", "    _str(b, '' if x is None else str(x))"]
            return out
        code, size, coerce = _PRIMITIVES[t.type]
        if not t.is_array:
            pad = [f"b += _pad(b, {size})"] if size > 1 else []
            return [*pad, f"b += _S{code}.pack({coerce.format(value)})"]
        if t.type in ("uint8", "byte"):
            out.append(f"a = {get}")
            out.append("a = bytes(a) if isinstance(a, bytes | bytearray | memoryview) else "
                       "bytes(int(x) & 255 for x in (a or ()))")  # fmt: skip
        else:
            out.append(f"a = [{coerce.format('x')} for x in ({get} or ())]")
        if t.is_fixed_size_array():
            filler = "b'\\0'" if t.type in ("uint8", "byte") else ("[0.0]" if code in "fd" else "[0]")
            out.append(f"a = (a + {filler} * {t.array_size})[:{t.array_size}]")
        else:
            if t.is_upper_bound:
                out.append(f"a = a[:{t.array_size}]")
            out += ["b += _pad(b, 4)", "b += _u32(len(a))"]
        if t.type in ("uint8", "byte"):
            out.append("b += a")
        else:
            if size > 1:
                out.append(f"if a: b += _pad(b, {size})")
            out.append(f"b += struct.pack('<%d{code}' % len(a), *a)")
        return out


def _pad(b: bytearray, size: int) -> bytes:
    return b"\0" * (-(len(b) - 4) % size)


def _str(b: bytearray, s: str) -> None:
    data = s.encode("utf-8")
    b += _pad(b, 4)
    b += struct.pack("<I", len(data) + 1)
    b += data
    b.append(0)


def compile_encoder(schema_name: str, schema_text: str) -> Callable[[dict[str, Any]], bytes]:
    """A function turning a message dict of ``schema_name`` (``pkg/msg/Type``) into CDR bytes."""
    parts = schema_name.split("/")
    top = f"{parts[0]}/{parts[-1]}"
    specs = _split_schema(schema_name, schema_text)
    compiler = _Compiler(specs)
    compiler.compile(top)
    namespace: dict[str, Any] = {
        "struct": struct,
        "_pad": _pad,
        "_str": _str,
        "_u32": struct.Struct("<I").pack,
        **{f"_S{code}": struct.Struct("<" + code) for code, _, _ in _PRIMITIVES.values()},
    }
    exec(compile("".join(compiler.sources.values()), f"<cdr {schema_name}>", "exec"), namespace)
    encode_into = namespace[compiler.fn_name(top)]

    def encode(message: dict[str, Any]) -> bytes:
        buf = bytearray(_HEADER)
        encode_into(buf, message)
        return bytes(buf)

    return encode
