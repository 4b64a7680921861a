"""Fingerprints of what a derived artefact was made from: source code by syntax tree, files by content.

Source files are compared by their syntax tree with docstrings removed
(:func:`syntax_dump`), so comments, docstrings and formatting never change a
fingerprint while any change of the code does. The TL table store
(:func:`mute_console.acoustics.tl_table.store.code_fingerprint`) and the plan
cache (:class:`mute_console.io.plan_cache.PlanCache`) both use this module.
"""

from __future__ import annotations

import ast
import contextlib
import hashlib
import json
import logging
from collections.abc import Iterable
from functools import cache
from pathlib import Path

from mute_console.errors import MuteError
from mute_console.outputs import write_text_atomic

log = logging.getLogger(__name__)

DIGEST_CHARS = 16
"""Hex characters kept of a per-file syntax digest."""


def strip_docstrings(tree: ast.AST) -> ast.AST:
    """``tree`` with the docstring of every module, class and function removed (in place)."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            body = node.body
            first = body[0] if body else None
            value = first.value if isinstance(first, ast.Expr) else None
            if isinstance(value, ast.Constant) and isinstance(value.value, str):
                node.body = body[1:] or [ast.Pass()]
    return tree


def syntax_dump(path: Path) -> str:
    """The syntax tree of the Python file ``path`` as text: no docstrings, comments or positions."""
    tree = strip_docstrings(ast.parse(path.read_text(), filename=str(path)))
    return ast.dump(tree, include_attributes=False)


def python_files(root: Path, entries: Iterable[str]) -> list[Path]:
    """The ``.py`` files named by ``entries`` (paths relative to ``root``), in order.

    A folder stands for its own ``*.py`` files (not its subfolders), sorted by
    name; entries that do not exist are left out.
    """
    out: list[Path] = []
    for rel in entries:
        path = root / rel
        files = sorted(path.glob("*.py")) if path.is_dir() else [path]
        out.extend(f for f in files if f.is_file())
    return out


def source_fingerprint(files: Iterable[Path], root: Path) -> str:
    """SHA-256 (hex) of the files' paths relative to ``root`` and their :func:`syntax_dump`, in order."""
    h = hashlib.sha256()
    for path in files:
        h.update(str(path.relative_to(root)).encode())
        h.update(syntax_dump(path).encode())
    return h.hexdigest()


@cache
def _syntax_digest(path: str, size: int, mtime_ns: int) -> str:
    return hashlib.sha256(syntax_dump(Path(path)).encode()).hexdigest()[:DIGEST_CHARS]


def source_digests(files: Iterable[Path], root: Path, memo: Path | None = None) -> dict[str, str]:
    """Path relative to ``root`` -> :data:`DIGEST_CHARS` hex of the SHA-256 of its :func:`syntax_dump`.

    Parsing takes seconds for the whole core, so each digest is kept in memory
    and, with ``memo``, in that JSON file, both keyed by the file's size and
    modification time: only a file whose size or time changed is parsed again
    (and keeps its digest when its code did not change).
    """
    stored: dict[str, list[object]] = {}
    if memo is not None and memo.is_file():
        with contextlib.suppress(OSError, ValueError):
            loaded = json.loads(memo.read_text(encoding="utf-8"))
            stored = loaded if isinstance(loaded, dict) else {}
    out: dict[str, str] = {}
    fresh: dict[str, list[object]] = {}
    for path in files:
        rel = str(path.relative_to(root))
        st = path.stat()
        entry = stored.get(rel)
        if isinstance(entry, list) and entry[:2] == [st.st_size, st.st_mtime_ns] and len(entry) == 3:
            digest = str(entry[2])
        else:
            digest = _syntax_digest(str(path), st.st_size, st.st_mtime_ns)
        out[rel] = digest
        fresh[rel] = [st.st_size, st.st_mtime_ns, digest]
    if memo is not None and fresh != stored:
        try:
            memo.parent.mkdir(parents=True, exist_ok=True)
            write_text_atomic(memo, json.dumps(fresh, sort_keys=True))
        except (OSError, MuteError) as exc:  # the memo only saves time
            log.warning("cannot keep code digests in %s: %s", memo, exc)
    return out


@cache
def _sha256(path: str, size: int, mtime_ns: int) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def file_sha256(path: Path) -> str:
    """SHA-256 (hex) of the file's bytes, kept in memory per size and modification time."""
    st = path.stat()
    return _sha256(str(path), st.st_size, st.st_mtime_ns)
