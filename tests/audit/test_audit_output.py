"""Rendering and --fix on hand-made reports (no geometry)."""

from __future__ import annotations

import json

import pytest
from lxml import etree

from setup_assist.audit import (
    AuditOptions,
    AuditReport,
    Contact,
    EntryAudit,
    fixed_srdf_text,
    format_junit,
    format_table,
)
from setup_assist.audit.locate import AuditInputError, find_srdf, read_srdf_text
from setup_assist.audit.output import report_to_dict
from setup_assist.audit.stats import p_upper_95
from setup_assist.fileio import dumps_json

SRDF = """<?xml version="1.0"?>\r
<robot name="r">\r
  <!-- <disable_collisions link1="a" link2="b" reason="Never"/> stays: a comment -->\r
    <disable_collisions link1="a" link2="b" reason="Never"/>\r
\t<disable_collisions link1="b" link2="c"   reason="Adjacent" />\r
    <disable_collisions link2="a" link1="b" reason="Never"/>\r
</robot>\r
"""


def _report():
    c = Contact(None, "a[0]:mesh", "b[0]:mesh", "mesh")
    return AuditReport(
        robot="r",
        srdf_path="r.srdf",
        srdf_robot="r",
        entries=(
            EntryAudit("b", "c", "Adjacent", 5, "confirmed", "the links are adjacent", current_reason="Adjacent"),
            EntryAudit(
                "a",
                "b",
                "Never",
                4,
                "unsafe",
                "collides",
                witness={"j1": 0.5},
                contact=c,
                min_distance=0.0,
                found_by="sampling",
            ),
            EntryAudit("b", "a", "Never", 6, "duplicate", "the pair is already listed (line 4)"),
            EntryAudit(
                "a", "c", "Never", 7, "near_miss", "close", min_distance=0.003, samples=100, p_upper_95=p_upper_95(100)
            ),
        ),
        options=AuditOptions(),
        uniform_samples=100,
        timing={"total": 1.23456},
    )


def test_p_upper_95():
    assert p_upper_95(0) is None
    assert p_upper_95(1) == pytest.approx(0.95)
    assert p_upper_95(100_000) == pytest.approx(3.0 / 100_000, rel=0.01)
    assert (1 - p_upper_95(1000)) ** 1000 == pytest.approx(0.05)


def test_fix_removes_every_entry_of_unsafe_pairs_and_nothing_else():
    new, removed = fixed_srdf_text(SRDF, _report())
    assert removed == [("a", "b")]
    lines = SRDF.splitlines(keepends=True)
    assert new == "".join(lines[:3] + [lines[4]] + lines[6:])  # both a/b entries go, the comment stays


def test_table_order_and_witness_line():
    t = format_table(_report())
    rows = [r.split()[0] for r in t.split("\n\n")[0].splitlines()[2:]]
    assert rows == ["unsafe", "near_miss", "duplicate", "confirmed"]
    assert "witness a / b: j1=0.5000" in t and "overlapping" in t
    assert "4 entries: 1 unsafe, 1 near_miss, 1 duplicate, 1 confirmed" in t


def test_json_is_deterministic_except_timing():
    a = report_to_dict(_report())
    assert a["timing"] == {"total": 1.235}
    b = report_to_dict(_report(), timing=False)
    assert "timing" not in b and dumps_json(b) == dumps_json(report_to_dict(_report(), timing=False))
    e = json.loads(dumps_json(a))["entries"][1]
    assert e["contact"] == {
        "depth": None,
        "depth_geometry": None,
        "element1": "a[0]:mesh",
        "element2": "b[0]:mesh",
        "geometry": "mesh",
    }


def test_junit_fails_only_unsafe():
    root = etree.fromstring(format_junit(_report()).encode())
    cases = root.findall("testsuite/testcase")
    assert [c.get("line") for c in cases] == ["5", "4", "6", "7"]
    assert [c.find("failure") is not None for c in cases] == [False, True, False, False]
    assert cases[3].find("system-out").text.startswith("near_miss:")
    assert root.get("failures") == "1" and root.find("testsuite").get("time") == "1.235"


def test_find_srdf_errors(tmp_path):
    with pytest.raises(AuditInputError) as e:
        find_srdf(tmp_path / "nope.srdf", "r")
    assert e.value.exit_code == 2
    (tmp_path / ".setup_assistant").write_text(
        "moveit_setup_assistant_config:\n  SRDF:\n    relative_path: config/gone.srdf\n"
    )
    with pytest.raises(AuditInputError, match="gone.srdf"):
        find_srdf(tmp_path, "r")
    # a .srdf.xacro is expanded as moveit_configs_utils does; one that does not expand is an input error
    x = tmp_path / "r.srdf.xacro"
    x.write_text('<robot name="r" xmlns:xacro="http://www.ros.org/wiki/xacro"><xacro:property name="l" value="a"/><disable_collisions link1="${l}" link2="b" reason="Never"/></robot>')
    assert 'link1="a"' in read_srdf_text(x)
    x.write_text('<robot name="r" xmlns:xacro="http://www.ros.org/wiki/xacro"><group name="${undefined}"/></robot>')
    with pytest.raises(AuditInputError, match="xacro"):
        read_srdf_text(x)
