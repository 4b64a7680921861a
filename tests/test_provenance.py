"""Code and file fingerprints: the TL table's code fingerprint and the plan cache's code digests."""

from __future__ import annotations

import ast
import hashlib
import json
import os
from pathlib import Path

from mute_console.acoustics.tl_table.store import CODE_FILES, code_fingerprint
from mute_console.paths import PROJECT_ROOT
from mute_console.provenance import file_sha256, python_files, source_digests, source_fingerprint


def _reference_fingerprint(root: Path, entries: tuple[str, ...]) -> str:
    """The TL table's code fingerprint as the shipped table's ``provenance_info_json`` records it."""

    def strip(tree: ast.AST) -> ast.AST:
        for node in ast.walk(tree):
            if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
                body = node.body
                first = body[0] if body else None
                value = first.value if isinstance(first, ast.Expr) else None
                if isinstance(value, ast.Constant) and isinstance(value.value, str):
                    node.body = body[1:] or [ast.Pass()]
        return tree

    h = hashlib.sha256()
    for rel in entries:
        entry = root / rel
        files = sorted(entry.glob("*.py")) if entry.is_dir() else [entry]
        for path in files:
            if not path.is_file():
                continue
            tree = strip(ast.parse(path.read_text(), filename=str(path)))
            h.update(str(path.relative_to(root)).encode())
            h.update(ast.dump(tree, include_attributes=False).encode())
    return h.hexdigest()[:16]


def test_tl_code_fingerprint_is_the_recorded_algorithm() -> None:
    assert code_fingerprint() == _reference_fingerprint(PROJECT_ROOT, CODE_FILES)


def _package(root: Path) -> list[Path]:
    (root / "pkg").mkdir()
    a = root / "pkg" / "a.py"
    b = root / "pkg" / "b.py"
    a.write_text('"""Module a."""\n\n\ndef f(x):\n    """Twice x."""\n    return 2 * x\n')
    b.write_text("class B:\n    y = 1\n")
    (root / "pkg" / "notes.txt").write_text("not code")
    return [a, b]


def test_fingerprint_ignores_docstrings_comments_and_layout(tmp_path: Path) -> None:
    a, b = _package(tmp_path)
    assert python_files(tmp_path, ("pkg", "missing.py")) == [a, b]
    before = source_fingerprint([a, b], tmp_path)
    assert before[:16] == _reference_fingerprint(tmp_path, ("pkg",))
    a.write_text('"""Another text."""\n\n# a comment\ndef f(x):\n    return 2 * (\n        x\n    )\n')
    assert source_fingerprint([a, b], tmp_path) == before
    a.write_text("def f(x):\n    return 3 * x\n")
    assert source_fingerprint([a, b], tmp_path) != before


def test_digests_are_kept_per_file_size_and_time(tmp_path: Path) -> None:
    a, b = _package(tmp_path)
    memo = tmp_path / "cache" / "digests.json"
    first = source_digests([a, b], tmp_path, memo=memo)
    assert set(first) == {"pkg/a.py", "pkg/b.py"} and memo.is_file()
    assert source_digests([a, b], tmp_path) == first  # same digests without the memo
    a.write_text('def f(x):\n    """Docstring only changes."""\n    return 2 * x\n')
    assert source_digests([a, b], tmp_path, memo=memo) == first
    b.write_text("class B:\n    y = 2\n")
    changed = source_digests([a, b], tmp_path, memo=memo)
    assert changed["pkg/a.py"] == first["pkg/a.py"] and changed["pkg/b.py"] != first["pkg/b.py"]
    stored = json.loads(memo.read_text())
    assert stored["pkg/b.py"][2] == changed["pkg/b.py"]


def test_a_memo_entry_is_trusted_only_for_the_same_size_and_time(tmp_path: Path) -> None:
    a, b = _package(tmp_path)
    memo = tmp_path / "digests.json"
    real = source_digests([a, b], tmp_path, memo=memo)
    st = a.stat()
    memo.write_text(json.dumps({"pkg/a.py": [st.st_size, st.st_mtime_ns, "forged"]}))
    assert source_digests([a, b], tmp_path, memo=memo)["pkg/a.py"] == "forged"
    os.utime(a, ns=(st.st_atime_ns, st.st_mtime_ns + 1_000_000))
    assert source_digests([a, b], tmp_path, memo=memo)["pkg/a.py"] == real["pkg/a.py"]
    memo.write_text("not json")
    assert source_digests([a, b], tmp_path, memo=memo) == real


def test_file_sha256(tmp_path: Path) -> None:
    path = tmp_path / "data.bin"
    path.write_bytes(b"abc" * 1000)
    assert file_sha256(path) == hashlib.sha256(b"abc" * 1000).hexdigest()


def test_the_plan_cache_fingerprints_the_planning_code_only() -> None:
    from mute_console.io.plan_cache import CODE_DIR, planning_code_files

    rel = {str(p.relative_to(CODE_DIR)) for p in planning_code_files()}
    assert {"planning/plan.py", "acoustics/tl_field.py", "scenario.py", "provenance.py"} <= rel
    assert not {r for r in rel if r.split("/")[0] in ("cli", "console", "io", "ros")}
