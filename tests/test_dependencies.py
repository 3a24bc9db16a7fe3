"""The declared dependencies cover every import, and requirements.txt pins every one of them
within its declared range (what ./dev and CI install on a fresh clone)."""

from __future__ import annotations

import ast
import re
import sys
from importlib import metadata
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "scripts"))
from lock_drift import locked_versions  # noqa: E402

tomllib = pytest.importorskip("tomllib", reason="tomllib is in the standard library from Python 3.11")
pytest.importorskip("packaging.requirements")
from packaging.requirements import Requirement  # noqa: E402


def _norm(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def _pyproject() -> dict:
    return tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))


def _declared(extra: str | None = None) -> list[Requirement]:
    proj = _pyproject()["project"]
    reqs = proj["dependencies"] if extra is None else proj["optional-dependencies"][extra]
    return [Requirement(r) for r in reqs]


def _imports(root: Path) -> set[str]:
    names: set[str] = set()
    for path in root.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                names.update(a.name.split(".")[0] for a in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split(".")[0])
    return names - set(sys.stdlib_module_names) - {"setup_assist"}


#: Modules that cmeel wheels install under ``cmeel.prefix`` (invisible to packages_distributions).
_CMEEL = {"coal": ["coal"], "pinocchio": ["pin"]}


def _owners_by_files(mod: str) -> set[str]:
    """Distributions that install a top-level file ``mod.*`` (extension modules without top_level.txt)."""
    out = set()
    for d in metadata.distributions():
        for f in d.files or ():
            if len(f.parts) == 1 and f.parts[0].split(".")[0] == mod:
                out.add(_norm(d.metadata["Name"]))
    return out


def test_every_library_import_is_a_declared_dependency():
    dists = {**_CMEEL, **metadata.packages_distributions()}
    declared = {_norm(r.name) for r in _declared()} | {_norm(r.name) for r in _declared("dask")}
    missing = {}
    for mod in sorted(_imports(REPO / "setup_assist")):
        owners = {_norm(d) for d in dists.get(mod, [])} or _owners_by_files(mod)
        assert owners, f"setup_assist imports {mod!r}, which no installed distribution provides"
        if not owners & declared:
            missing[mod] = sorted(owners)
    assert not missing, f"imported but not declared in pyproject.toml [project.dependencies]: {missing}"


def test_lock_pins_every_declared_dependency_within_its_range():
    locked = locked_versions((REPO / "requirements.txt").read_text(encoding="utf-8"))
    for extra in (None, "test", "dask"):
        for req in _declared(extra):
            if req.marker is not None and not req.marker.evaluate():
                continue
            name = _norm(req.name)
            assert name in locked, f"{req.name} is declared but not pinned in requirements.txt (run ./dev lock)"
            assert req.specifier.contains(locked[name], prereleases=True), (
                f"requirements.txt pins {req.name}=={locked[name]}, outside the declared {req.specifier}"
            )


def test_every_pin_of_the_lock_has_hashes():
    text = (REPO / "requirements.txt").read_text(encoding="utf-8")
    blocks = re.split(r"\n(?=[A-Za-z0-9])", text.split("\n", 2)[2])
    pins = [b for b in blocks if "==" in b.split("\n", 1)[0]]
    assert len(pins) > 50
    for b in pins:
        assert "--hash=sha256:" in b, f"no hash for {b.splitlines()[0]}"


def test_the_locked_versions_are_the_installed_ones():
    """The venv the suite runs in is the lock (skipped in ./dev test --latest's venv, which drifts on purpose)."""
    if Path(sys.prefix).name == ".venv-latest":
        pytest.skip("the --latest venv resolves the newest allowed versions on purpose")
    locked = locked_versions((REPO / "requirements.txt").read_text(encoding="utf-8"))
    if Path(sys.prefix).resolve() != (REPO / ".venv").resolve():
        pytest.skip(f"not running in {REPO / '.venv'} (the venv ./dev builds from the lock)")
    wrong = {}
    for name, version in locked.items():
        try:
            have = metadata.version(name)
        except metadata.PackageNotFoundError:
            wrong[name] = (version, None)
            continue
        if have != version:
            wrong[name] = (version, have)
    assert not wrong, f"installed versions differ from requirements.txt (locked, installed): {wrong}"


def test_pylock_holds_the_same_pins_as_requirements_txt():
    # pylock.toml (PEP 751) is written by ./dev lock from requirements.txt's pins
    pins = re.findall(r"^([A-Za-z0-9][A-Za-z0-9._-]*)==([^\s;\\]+)", (REPO / "requirements.txt").read_text(), re.M)
    lock = tomllib.loads((REPO / "pylock.toml").read_text(encoding="utf-8"))
    assert lock["lock-version"] == "1.0"
    assert sorted((_norm(n), v) for n, v in pins) == sorted((_norm(p["name"]), p["version"]) for p in lock["packages"])
    assert all(p.get("wheels") or p.get("sdist") for p in lock["packages"])
