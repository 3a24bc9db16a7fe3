"""Shared fixtures: the bundled demo robot and robots of example-robot-data."""

from __future__ import annotations

import os
import subprocess
import sys
import sysconfig
import time
from pathlib import Path

import pytest

from setup_assist import corpus

REPO = Path(__file__).resolve().parents[1]
DEMO_XACRO = REPO / "robots" / "demo_arm" / "urdf" / "demo_arm.urdf.xacro"


@pytest.fixture(scope="session")
def demo_xacro() -> Path:
    """The bundled demo arm's top-level xacro file."""
    assert DEMO_XACRO.is_file(), DEMO_XACRO
    return DEMO_XACRO


@pytest.fixture(scope="session")
def demo_model(demo_xacro):
    """The bundled demo arm (with gripper), loaded."""
    from setup_assist.model import load_robot

    return load_robot(demo_xacro)


@pytest.fixture(scope="session")
def erd_share() -> Path:
    """example-robot-data's share dir; skips the test when the package is absent."""
    share = corpus.find_share()
    if share is None:
        pytest.skip("example-robot-data is not installed (pip install example-robot-data)")
    return share


@pytest.fixture(scope="session")
def erd(erd_share):
    """``erd(name) -> CorpusRobot`` for robots of example-robot-data."""

    def get(name: str) -> corpus.CorpusRobot:
        r = corpus.locate(name)
        if not r.urdf.is_file():
            pytest.skip(f"example-robot-data has no {r.urdf}")
        return r

    return get


_MODELS: dict = {}


@pytest.fixture(scope="session")
def erd_model(erd):
    """``erd_model(name) -> RobotModel`` loaded once per session."""
    from setup_assist.model import LoadOptions, load_robot

    def get(name: str):
        if name not in _MODELS:
            r = erd(name)
            _MODELS[name] = load_robot(r.urdf, LoadOptions(package_paths=r.package_paths))
        return _MODELS[name]

    return get


@pytest.fixture(scope="session")
def dask_client():
    """A real two-worker Dask cluster on loopback (worker processes, one thread each), shared by
    every test that needs one (skips where ``distributed`` is not installed)."""
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=":0"
    )
    client = distributed.Client(cluster, set_as_default=False)
    try:
        yield client
    finally:
        client.close()
        cluster.close()


@pytest.fixture(scope="session")
def check_sarif():
    """``check_sarif(doc)``: raise unless ``doc`` is valid SARIF 2.1.0 (the OASIS schema in tests/data)."""
    import json

    jsonschema = pytest.importorskip("jsonschema")
    schema = json.loads((REPO / "tests" / "data" / "sarif-schema-2.1.0.json").read_text(encoding="utf-8"))
    validator = jsonschema.Draft4Validator(schema)

    def check(doc: dict) -> None:
        errors = sorted(validator.iter_errors(doc), key=lambda e: list(e.absolute_path))
        assert not errors, "\n".join(f"{list(e.absolute_path)}: {e.message}" for e in errors[:10])

    return check


# --- the wheel, built and installed as a user would (tests/emit/test_emit_wheel.py, tests/test_action.py)


@pytest.fixture(scope="session")
def wheel(tmp_path_factory) -> Path:
    pytest.importorskip("build", reason="the wheel test needs 'build' (the test extra)")
    pytest.importorskip("hatchling", reason="the wheel test needs 'hatchling' (the test extra)")
    out = tmp_path_factory.mktemp("wheel")
    cmd = [sys.executable, "-m", "build", "--wheel", "--no-isolation", "--outdir", str(out), str(REPO)]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300, cwd=out)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    (whl,) = out.glob("setup_assist-*.whl")
    return whl


def _lock_site_pth(site: Path) -> str:
    """A ``.pth`` text: ``site`` on the path, then the lines of its own ``.pth`` files (paths made
    absolute) except those of an editable install."""
    lines = [str(site)]
    for pth in sorted(site.glob("*.pth")):
        if "editable" in pth.name or pth.stem.lower().replace("-", "_").endswith("setup_assist"):
            continue
        for line in pth.read_text(encoding="utf-8").splitlines():
            if not line.strip() or line.startswith("#"):
                continue
            lines.append(line if line.startswith(("import ", "import\t")) else str((site / line).resolve()))
    return "\n".join(lines) + "\n"


@pytest.fixture(scope="session")
def fresh_venv(wheel, tmp_path_factory) -> Path:
    """A venv outside the checkout with the wheel installed (``--no-deps``) over the lock's packages."""
    t0 = time.perf_counter()
    venv = tmp_path_factory.mktemp("fresh") / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=120)
    py = venv / "bin" / "python"
    fresh_site = Path(
        subprocess.run(
            [str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    )
    (fresh_site / "_setup_assist_lock.pth").write_text(_lock_site_pth(Path(sysconfig.get_paths()["purelib"])))
    r = subprocess.run(
        [str(py), "-m", "pip", "install", "-q", "--no-deps", "--no-index", "--ignore-installed", str(wheel)],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "PIP_DISABLE_PIP_VERSION_CHECK": "1"},
    )
    assert r.returncode == 0, r.stderr
    print(f"fresh venv with the wheel in {time.perf_counter() - t0:.1f} s")
    return venv


#: session fixtures too costly to build on every xdist worker: their tests share one worker
#: (``--dist loadgroup``), the first fixture a test uses naming the group
ONE_WORKER = {"dask_client": "dask", "wheel": "wheel"}  # one LocalCluster; one wheel build + venv


def pytest_collection_modifyitems(config, items):
    """Every test of the shared Dask cluster on one xdist worker, so a parallel run starts one
    LocalCluster, not one per worker; likewise the tests of the built wheel (:data:`ONE_WORKER`)."""
    for item in items:
        names = getattr(item, "fixturenames", ())
        group = next((g for f, g in ONE_WORKER.items() if f in names), None)
        if group is not None and item.get_closest_marker("xdist_group") is None:
            item.add_marker(pytest.mark.xdist_group(group))


def pytest_deselected(items):
    """For ``./dev test``: the ids of the tests marked ``serial`` that ``-m "not serial"`` left out,
    to ``$SETUP_ASSIST_SERIAL_LIST``, so its serial pass runs only when there are some. Every xdist
    worker collects the same items; each writes the whole list (atomically) and the last one stays."""
    out = os.environ.get("SETUP_ASSIST_SERIAL_LIST")
    serial = [i.nodeid for i in items if i.get_closest_marker("serial") is not None]
    if not out or not serial:
        return
    tmp = Path(f"{out}.{os.getpid()}")
    tmp.write_text("".join(f"{n}\n" for n in serial), encoding="utf-8")
    os.replace(tmp, out)
