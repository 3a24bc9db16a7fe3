"""Shared fixtures: the bundled demo robot and robots of example-robot-data."""

from __future__ import annotations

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
