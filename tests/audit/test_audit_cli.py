"""``setup-assist audit``: exit codes, JSON, JUnit, --fix, config packages."""

from __future__ import annotations

import json
import shutil

import pytest
from lxml import etree

from setup_assist.cli import main

pytestmark = pytest.mark.erd

FAST = ["--samples", "0", "--jobs", "1", "-q"]


@pytest.fixture(scope="module")
def panda(erd):
    r = erd("panda")
    return [str(r.urdf), "--package-path", str(r.share)], r


def test_planted_srdf_exits_1_with_reports(panda, audit_data, tmp_path):
    args, _ = panda
    out_json, out_xml, out_fix = tmp_path / "a.json", tmp_path / "a.xml", tmp_path / "fixed.srdf"
    src = audit_data / "panda_planted.srdf"
    rc = main(
        ["audit", *args, str(src), *FAST, "--json", str(out_json), "--junit", str(out_xml), "--fix", str(out_fix)]
    )
    assert rc == 1
    doc = json.loads(out_json.read_text())
    assert doc["unsafe"] == 2 and doc["samples"] == 200 and doc["seed"] == 0 and doc["geometry"] == "hull"
    for e in doc["entries"]:
        assert {"link1", "link2", "reason", "verdict", "witness", "min_distance", "samples", "p_upper_95"} <= set(e)
    unsafe = [e for e in doc["entries"] if e["verdict"] == "unsafe"]
    assert {(e["link1"], e["link2"]) for e in unsafe} == {
        ("panda_link0", "panda_link6"),
        ("panda_link2", "panda_link6"),
    }
    assert all(isinstance(e["witness"], dict) and len(e["witness"]) == 8 for e in unsafe)
    assert all(e["witness"] is None for e in doc["entries"] if e["verdict"] == "confirmed")

    # JUnit: one testcase per entry, failures = unsafe entries
    root = etree.parse(str(out_xml)).getroot()
    cases = root.findall(".//testcase")
    assert len(cases) == len(doc["entries"]) == 12
    failed = [c for c in cases if c.find("failure") is not None]
    assert len(failed) == 2 == int(root.get("failures"))
    assert all("witness:" in c.find("failure").text for c in failed)
    assert {c.get("line") for c in failed} == {"12", "13"}

    # --fix: exactly the two unsafe lines are gone, every other byte is kept
    before = src.read_bytes().decode()
    after = out_fix.read_bytes().decode()
    kept = [ln for ln in before.splitlines(keepends=True) if 'link2="panda_link6" reason="Never"' not in ln]
    assert after == "".join(kept) and len(kept) == len(before.splitlines()) - 2

    # the fixed SRDF has no unsafe entry left (its stale ones remain)
    assert main(["audit", *args, str(out_fix), *FAST]) == 0


def test_correct_srdf_exits_0_and_prints_a_table(panda, capsys):
    args, r = panda
    assert main(["audit", *args, str(r.srdf), "--samples", "500", "--jobs", "1"]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    assert lines[0].split()[:3] == ["verdict", "link1", "link2"]
    assert "35 entries: 35 confirmed" in out


def test_json_to_stdout(panda, audit_data, capsys):
    args, _ = panda
    rc = main(["audit", *args, str(audit_data / "panda_planted.srdf"), *FAST, "--json", "-"])
    doc = json.loads(capsys.readouterr().out)
    assert rc == 1 and doc["counts"]["unsafe"] == 2


def test_table_is_sorted_by_severity(panda, audit_data, capsys):
    from setup_assist.audit.types import severity_rank

    args, _ = panda
    main(["audit", *args, str(audit_data / "panda_planted.srdf"), "--samples", "0", "--jobs", "1"])
    rows = capsys.readouterr().out.split("\n\n")[0].splitlines()[2:]
    ranks = [severity_rank(r.split()[0]) for r in rows]
    assert ranks == sorted(ranks) and rows[0].startswith("unsafe")


def test_config_package_directory(panda, audit_data, tmp_path):
    args, _ = panda
    pkg = tmp_path / "panda_moveit_config"
    (pkg / "config").mkdir(parents=True)
    shutil.copy(audit_data / "panda_planted.srdf", pkg / "config" / "custom.srdf")
    (pkg / ".setup_assistant").write_text(
        "moveit_setup_assistant_config:\n  srdf:\n    relative_path: config/custom.srdf\n"
    )
    assert main(["audit", *args, str(pkg), *FAST]) == 1
    # fallback: config/<robot>.srdf when .setup_assistant names none
    (pkg / ".setup_assistant").write_text("moveit_setup_assistant_config: {}\n")
    shutil.copy(audit_data / "panda_planted.srdf", pkg / "config" / "panda.srdf")
    assert main(["audit", *args, str(pkg), *FAST]) == 1


@pytest.mark.parametrize(
    "srdf_text,message",
    [
        (None, "no such SRDF file"),
        # an entry without link2 is skipped as srdfdom skips it (see test_moveit_reading); another
        # root element is what srdfdom refuses
        ("<robt name='panda'><disable_collisions link1='a' link2='b'/></robt>", "expected <robot>"),
        ("<robot name='panda'", "malformed XML"),
    ],
)
def test_bad_srdf_exits_2(panda, tmp_path, capsys, srdf_text, message):
    args, _ = panda
    p = tmp_path / "x.srdf"
    if srdf_text is not None:
        p.write_text(srdf_text)
    assert main(["audit", *args, str(p), *FAST]) == 2
    err = capsys.readouterr().err
    assert message in err and str(p) in err


def test_usage_errors_exit_2(panda, tmp_path, capsys, audit_data):
    args, r = panda
    with pytest.raises(SystemExit) as ex:  # argparse
        main(["audit", *args, str(r.srdf), "--samples", "-3"])
    assert ex.value.code == 2
    missing = str(tmp_path / "no_decomposition")
    assert main(["audit", *args, str(r.srdf), "--geometry", "decomposed", "--decomposition-dir", missing]) == 2
    assert main(["audit", *args, str(r.srdf), "--decomposition-dir", missing]) == 2  # needs --geometry decomposed
    assert main(["audit", str(tmp_path / "none.urdf"), str(r.srdf)]) == 2  # unreadable robot
    empty = tmp_path / "pkg"
    empty.mkdir()
    assert main(["audit", *args, str(empty), *FAST]) == 2
    assert "config/panda.srdf" in capsys.readouterr().err
