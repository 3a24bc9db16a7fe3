"""``setup-assist batch`` on real robots: a fleet of >= 20, failures isolated, incremental reruns."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from batch_helpers import DEMO, FLEET

from setup_assist.cli import main


def _demo(name: str, args: str) -> str:
    return f"{{name: {name}, path: {DEMO}, xacro_args: {{{args}}}, package_paths: [{DEMO.parents[2]}]}}"


def _tree(d: Path, skip=("batch.json",)) -> dict[str, bytes]:
    return {str(p.relative_to(d)): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file() and p.name not in skip}


@pytest.mark.slow
def test_fleet_of_20_robots_then_a_rerun_skips_every_robot(write_manifest, erd_robot_path, tmp_path, capsys):
    entries = [erd_robot_path(r) for r in FLEET]
    entries += [  # variants by xacro args
        _demo("demo_gripper", "with_gripper: 'true'"),
        _demo("demo_no_gripper", "with_gripper: 'false'"),
        _demo("demo_prefixed", "prefix: 'left_', with_gripper: 'false'"),
    ]
    manifest = write_manifest(entries)
    out = tmp_path / "out"
    rc = main(["batch", str(manifest), "-o", str(out), "-j", "1", "-q"])
    summary = json.loads((out / "summary.json").read_text())
    bad = [(r["name"], r["message"]) for r in summary["robots"] if r["status"] != "ok"]
    assert rc == 0, bad
    n = len(entries)
    assert n >= 20
    assert summary["counts"]["total"] == summary["counts"]["ok"] == n
    names = [r["name"] for r in summary["robots"]]
    for name in names:
        pkg = out / name / f"{name}_moveit_config"
        assert (pkg / "package.xml").is_file()
        assert list((pkg / "config").glob("*.srdf"))
        assert (out / name / "report.html").is_file() and (out / name / "audit.json").is_file()
    # JUnit: one testsuite per robot, one testcase per stage
    root = ET.parse(out / "junit.xml").getroot()
    suites = root.findall("testsuite")
    assert [s.get("name") for s in suites] == names
    assert all(
        [c.get("name") for c in s.findall("testcase")] == ["generate", "validate", "audit", "report"] for s in suites
    )
    assert root.get("failures") == "0" and root.get("errors") == "0"
    # the HTML index links every robot's report
    index = (out / "index.html").read_text()
    for name in names:
        assert f'href="{name}/report.html"' in index
    # the demo variants differ by their xacro args
    acm = {
        v: json.loads((out / v / "acm.json").read_text()) for v in ("demo_gripper", "demo_no_gripper", "demo_prefixed")
    }
    assert len(acm["demo_gripper"]["links"]) > len(acm["demo_no_gripper"]["links"])
    assert all(ln.startswith("left_") for ln in acm["demo_prefixed"]["links"])

    before = _tree(out / names[0])
    capsys.readouterr()
    rc2 = main(["batch", str(manifest), "-o", str(out), "-j", "1"])
    err = capsys.readouterr().err
    assert rc2 == 0
    again = json.loads((out / "summary.json").read_text())
    assert again["counts"]["skipped"] == n
    assert all(r["skipped"] for r in again["robots"])
    assert err.count("(unchanged, skipped)") == n and f"[{n}/{n}]" in err  # progress: robots done / total
    assert _tree(out / names[0]) == before  # earlier results kept untouched


def test_failing_robot_never_stops_the_others_and_only_changed_robots_rerun(write_manifest, erd_robot_path, tmp_path):
    broken = tmp_path / "broken.urdf"
    broken.write_text('<robot name="broken">\n  <link name="a"/>\n  <joint name="j" type="revolute">\n</robot>\n')
    ur5 = erd_robot_path("ur_description/urdf/ur5_robot.urdf")
    pend = erd_robot_path("double_pendulum_description/urdf/double_pendulum.urdf")
    entries = [ur5, str(broken), f"{{name: pend, path: {pend}}}"]
    manifest = write_manifest(entries, stages="generate, audit")
    out = tmp_path / "out"
    assert main(["batch", str(manifest), "-o", str(out), "-j", "1", "-q"]) == 1
    s = json.loads((out / "summary.json").read_text())
    status = {r["name"]: r["status"] for r in s["robots"]}
    assert status == {"ur5_robot": "ok", "broken": "failed", "pend": "ok"}
    msg = next(r["message"] for r in s["robots"] if r["name"] == "broken")
    assert "broken.urdf" in msg  # the loader's location reaches the summary
    suite = next(x for x in ET.parse(out / "junit.xml").getroot() if x.get("name") == "broken")
    cases = suite.findall("testcase")  # the load failure shows on the first stage, the rest are skipped
    assert cases[0].find("failure") is not None and "broken.urdf" in cases[0].find("failure").get("message")
    assert all(c.find("skipped") is not None for c in cases[1:])
    srdf = next((out / "pend" / "pend_moveit_config" / "config").glob("*.srdf"))
    pend_srdf = srdf.read_bytes()

    # change one robot's options: only it re-runs (a robot that does not load has no fingerprint: it is
    # tried again every time, which costs only the failed load)
    text = manifest.read_text().replace(
        f"{{name: pend, path: {pend}}}", f"{{name: pend, path: {pend}, options: {{seed: 9}}}}"
    )
    manifest.write_text(text)
    assert main(["batch", str(manifest), "-o", str(out), "-j", "1", "-q"]) == 1
    s2 = {r["name"]: r for r in json.loads((out / "summary.json").read_text())["robots"]}
    assert s2["ur5_robot"]["skipped"] and not s2["pend"]["skipped"]
    assert s2["pend"]["status"] == "ok" and s2["broken"]["status"] == "failed"
    acm = json.loads((out / "pend" / "acm.json").read_text())
    assert acm["seed"] == 9
    assert srdf.read_bytes() != pend_srdf or acm["counts"]  # regenerated with the new seed

    # outputs removed by hand: the robot runs again
    (out / "ur5_robot" / "audit.json").unlink()
    assert main(["batch", str(manifest), "-o", str(out), "-j", "1", "-q"]) == 1
    s3 = {r["name"]: r for r in json.loads((out / "summary.json").read_text())["robots"]}
    assert not s3["ur5_robot"]["skipped"] and (out / "ur5_robot" / "audit.json").is_file()


@pytest.mark.slow
def test_batch_on_dask_is_byte_identical_to_local(write_manifest, erd_robot_path, tmp_path, dask_client):
    from setup_assist.batch import BatchOptions, load_manifest, run_batch
    from setup_assist.executors import DaskExecutor

    entries = [erd_robot_path(r) for r in ("ur_description/urdf/ur5_robot.urdf", "xarm_description/urdf/xarm7.urdf")]
    m = load_manifest(write_manifest(entries, stages="generate, audit", samples=8000))
    local = run_batch(m, BatchOptions(output=tmp_path / "local", jobs=2))
    dask = run_batch(m, BatchOptions(output=tmp_path / "dask", executor=DaskExecutor(dask_client)))
    assert [r.status for r in local] == [r.status for r in dask] == ["ok", "ok"]
    for r in local:
        a, b = _tree(tmp_path / "local" / r.name), _tree(tmp_path / "dask" / r.name)
        assert a.keys() == b.keys() and "acm.json" in a and "audit.json" in a
        # audit.json names the audited SRDF by its absolute path: the only difference allowed
        b["audit.json"] = b["audit.json"].replace(str(tmp_path / "dask").encode(), str(tmp_path / "local").encode())
        assert {k for k in a if a[k] != b[k]} == set()


def test_only_runs_the_named_robots_and_json_goes_to_stdout(write_manifest, erd_robot_path, tmp_path, capsys):
    pend = erd_robot_path("double_pendulum_description/urdf/double_pendulum.urdf")
    simple = erd_robot_path("double_pendulum_description/urdf/double_pendulum_simple.urdf")
    manifest = write_manifest([pend, simple], stages="generate")
    out = tmp_path / "out"
    assert (
        main(["batch", str(manifest), "-o", str(out), "-j", "1", "--only", "double_pendulum_simple", "--json", "-"])
        == 0
    )
    s = json.loads(capsys.readouterr().out)
    by = {r["name"]: r for r in s["robots"]}
    assert by["double_pendulum"]["status"] == "skipped" and by["double_pendulum"]["skipped"]
    assert by["double_pendulum_simple"]["status"] == "ok" and not by["double_pendulum_simple"]["skipped"]
    assert s["counts"] == {"total": 2, "done": 2, "ok": 1, "failed": 0, "error": 0, "skipped": 1}
    assert not (out / "double_pendulum").exists() and (out / "double_pendulum_simple" / "batch.json").is_file()
    assert main(["batch", str(manifest), "-o", str(out), "--only", "nosuch", "-q"]) == 2
