"""The public API of ``mute_console``: every ``__all__`` name resolves, the import stays light, and the
usage example of the module docstring (``examples/07_public_api.py``) runs."""

from __future__ import annotations

import runpy
import subprocess
import sys
import textwrap

import pytest

import mute_console
from mute_console.paths import PROJECT_ROOT

EXAMPLE = PROJECT_ROOT / "examples" / "07_public_api.py"


def _docstring_example() -> str:
    """The indented code block after ``::`` in the module docstring, dedented."""
    doc = mute_console.__doc__ or ""
    block: list[str] = []
    for line in doc.split("::\n", 1)[1].splitlines():
        if line.strip() and not line.startswith("    "):
            break
        block.append(line)
    return textwrap.dedent("\n".join(block)).strip("\n")


def test_every_public_name_resolves() -> None:
    assert len(mute_console.__all__) == len(set(mute_console.__all__)) <= 25
    assert set(mute_console.__all__) == {"__version__", *mute_console._PUBLIC}
    for name in mute_console.__all__:
        assert getattr(mute_console, name) is not None, name
    assert set(mute_console.__all__) <= set(dir(mute_console))
    assert "jomopans-echo" in mute_console.SOURCE_LEVEL_MODELS.names()
    assert "analytic" in mute_console.FIELDS.names() and len(mute_console.PROPAGATION_MODELS) > 1
    with pytest.raises(AttributeError, match="no attribute 'plan'"):
        _ = mute_console.plan  # type: ignore[attr-defined]


def test_importing_the_package_loads_no_planner() -> None:
    code = "import sys, mute_console; print(sorted(m for m in sys.modules if m.startswith('mute_console')))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "['mute_console']"


def test_the_docstring_example_is_the_numbered_example_and_runs(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    lines = _docstring_example().splitlines()
    assert len([line for line in lines if line]) <= 10 and lines[0] == "import mute_console as mc"
    body = EXAMPLE.read_text().split("def main() -> None:\n", 1)[1].split("\n\n\nif __name__", 1)[0]
    assert textwrap.dedent(body).strip("\n").splitlines() == lines
    monkeypatch.chdir(PROJECT_ROOT)
    runpy.run_path(str(EXAMPLE), run_name="__main__")
    out = capsys.readouterr().out
    assert out.startswith("J_s ") and "dB re 1 uPa^2 h" in out and "jomopans-echo" in out
