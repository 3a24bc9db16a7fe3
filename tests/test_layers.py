"""One direction of dependencies: the layer contract of pyproject.toml holds, two ways.

Our own ``ast`` walk of every import (function-level and ``TYPE_CHECKING`` ones included; see
scripts/layers.py) finds no upward import and no file-level cycle; ``lint-imports`` (import-linter)
rejects a copy of the package with one of the cycles the contract replaced put back; and
docs/design.md draws exactly the contract's layers.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "scripts"))
pytest.importorskip("tomllib", reason="tomllib is in the standard library from Python 3.11")
import layers  # noqa: E402

#: Imports that closed the loops this contract broke (file, line to append inside a function).
RESTORED = {
    "audit-collision": ("collision/safety.py", "from setup_assist.audit import core"),
    "emit-description": ("emit/vendor.py", "from setup_assist.emit.description import urdf_reference"),
    "runtime-execution": ("runtime/execution_sim.py", "from setup_assist.runtime.execution import check_execution"),
    "runtime-package": ("runtime/layout.py", "from setup_assist.runtime.package import srdf_text"),
}


def _copy(tmp_path: Path, restore: str | None = None) -> Path:
    """The package and pyproject.toml under ``tmp_path``, with one old import put back (lazily, in a function)."""
    shutil.copytree(REPO / "setup_assist", tmp_path / "setup_assist", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(REPO / "pyproject.toml", tmp_path / "pyproject.toml")
    if restore:
        rel, line = RESTORED[restore]
        f = tmp_path / "setup_assist" / rel
        f.write_text(f.read_text() + f"\n\ndef _restored():\n    {line}\n\n    return None\n")
    return tmp_path


def test_no_upward_import_and_no_file_level_cycle():
    edges = layers.import_graph(REPO)
    assert len(edges) > 300, "the walk sees the package's imports"
    assert any(e.lazy for e in edges), "function-level imports are in the graph"
    assert layers.violations(edges, layers.contracts()) == []
    assert layers.cycles(edges) == []


@pytest.mark.parametrize("restore", sorted(RESTORED))
def test_the_ast_walk_finds_a_restored_cycle(tmp_path, restore):
    root = _copy(tmp_path, restore)
    edges = layers.import_graph(root)
    rel, _ = RESTORED[restore]
    mod = "setup_assist." + rel.removesuffix(".py").replace("/", ".")
    assert any(mod in c for c in layers.cycles(edges)), layers.cycles(edges)
    bad = layers.violations(edges, layers.contracts(root / "pyproject.toml"))
    assert any(b.split(":")[1].strip() == mod for b in bad), bad


def test_the_ast_walk_finds_an_upward_import_and_a_dependency_between_independent_stages(tmp_path):
    root = _copy(tmp_path)
    f = root / "setup_assist" / "model" / "kinematics.py"
    f.write_text(f.read_text() + "\n\ndef _up():\n    from setup_assist.runtime import scene\n")
    g = root / "setup_assist" / "validate" / "checks.py"
    g.write_text(g.read_text() + "\n\ndef _side():\n    import setup_assist.emit.acm\n")
    bad = layers.violations(layers.import_graph(root), layers.contracts(root / "pyproject.toml"))
    assert any(b.startswith("pipeline: setup_assist.model.kinematics:") and "a layer above" in b for b in bad), bad
    assert any(b.startswith("stages: setup_assist.validate.checks:") for b in bad), bad


def _lint_imports(root: Path) -> subprocess.CompletedProcess:
    exe = shutil.which("lint-imports", path=str(Path(sys.executable).parent))
    if exe is None:
        pytest.skip("lint-imports (import-linter) is not installed")
    env = dict(os.environ, PYTHONPATH=str(root))
    return subprocess.run(
        [exe, "--config", str(root / "pyproject.toml"), "--no-cache"],
        cwd=root,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )


@pytest.mark.slow
def test_lint_imports_passes_on_the_package_and_fails_on_a_restored_cycle(tmp_path):
    ok = _lint_imports(_copy(tmp_path / "ok"))
    assert ok.returncode == 0, ok.stdout + ok.stderr
    for name in sorted(RESTORED):
        r = _lint_imports(_copy(tmp_path / name, name))
        assert r.returncode == 1, (name, r.stdout + r.stderr)
        assert "BROKEN" in r.stdout, (name, r.stdout)


def test_design_md_draws_the_contract():
    text = (REPO / "docs" / "design.md").read_text(encoding="utf-8")
    assert layers.docs_block(text) == layers.picture(layers.contracts()), "run: python scripts/layers.py --write-docs"


def test_no_module_over_600_lines():
    """Rooms you can read in one sitting: split a module along its seam before it grows past 600."""
    long = {
        str(p.relative_to(REPO)): n
        for p in sorted((REPO / "setup_assist").rglob("*.py"))
        if (n := len(p.read_text(encoding="utf-8").splitlines())) > 600
    }
    assert long == {}
