"""Reading the stages' JSON files: real documents round-trip, malformed ones fail with the file named."""

from __future__ import annotations

import pytest

from setup_assist.report.inputs import (
    ReportInputError,
    find_package_srdf,
    load_json_file,
    parse_acm,
    parse_audit,
    parse_decomposition,
)


def test_acm_json_of_the_collision_stage(demo_acm):
    run = parse_acm(demo_acm)
    assert (run.samples, run.seed, run.geometry, run.backend) == (1000, 3, demo_acm["geometry"], demo_acm["backend"])
    assert run.elapsed_s == demo_acm["elapsed_s"] and run.robot == "demo_arm"
    assert len(run.pairs) == len(demo_acm["pairs"])
    for p, d in zip(run.pairs, demo_acm["pairs"]):
        assert (p.link1, p.link2, p.reason, p.collisions, p.samples) == (
            d["link1"],
            d["link2"],
            d["reason"],
            d["collisions"],
            d["samples"],
        )
        assert (dict(p.witness) if p.witness else None) == d.get("witness")
    assert ("min_collision_fraction", "0.95") in run.extra


def test_audit_json_of_the_audit_stage(panda_case):
    doc = panda_case["audit"]
    run = parse_audit(doc)
    assert len(run.entries) == len(doc["entries"]) and run.samples == doc["samples"] and run.seed == doc["seed"]
    assert run.elapsed_s == doc["timing"]["total"]
    unsafe = [e for e in run.entries if e.verdict == "unsafe"]
    assert sorted(tuple(sorted((e.link1, e.link2))) for e in unsafe) == sorted(panda_case["planted"])
    for e in unsafe:
        assert e.witness is not None and e.min_distance < 0 and e.line is not None
        assert any(k == "contact" and "deep" not in v and "mm" in v for k, v in e.details)
    # the list form is accepted too
    assert parse_audit(doc["entries"]).entries == run.entries


def test_decomposition_json_of_the_geometry_stage(demo_decomposition):
    doc = demo_decomposition
    run = parse_decomposition(doc)
    assert [(e.link, e.pieces) for e in run.elements] == [(r["link"], r["pieces"]) for r in doc["elements"]]
    for e, r in zip(run.elements, doc["elements"]):
        assert e.label == f"{r['link']}[{r['index']}]:mesh" and e.method == r["method"]
        assert (e.hull_volume, e.union_volume, e.original_volume) == (
            r["hull_volume"],
            r["union_volume"],
            r["original_volume"],
        )
    assert any(e.pieces > 1 for e in run.elements)  # the concave upper arm


@pytest.mark.parametrize(
    ("parser", "doc", "needle"),
    [
        (parse_acm, {"pairs": [{"link1": "a"}]}, "pairs[0].link2 is missing"),
        (
            parse_acm,
            {"pairs": [{"link1": "a", "link2": "b", "collisions": "many"}]},
            "pairs[0].collisions: expected a number",
        ),
        (
            parse_acm,
            {"pairs": [{"link1": "a", "link2": "b", "witness": [1, 2]}]},
            "pairs[0].witness: expected an object",
        ),
        (parse_acm, {"links": []}, "no list under any of 'pairs'"),
        (parse_acm, "text", "expected a JSON object or list"),
        (parse_audit, [{"link1": "a", "link2": "b"}], "entries[0].verdict is missing"),
        (parse_decomposition, {"elements": [{"pieces": 2}]}, "no 'link'"),
    ],
)
def test_malformed_documents_name_the_file(parser, doc, needle):
    with pytest.raises(ReportInputError) as ei:
        parser(doc, "in.json")
    assert needle in ei.value.message and ei.value.path == "in.json" and ei.value.exit_code == 2


def test_json_syntax_error_has_a_line(tmp_path):
    p = tmp_path / "bad.json"
    p.write_text('{\n  "pairs": [\n    {"link1": "a",,}\n  ]\n}\n')
    with pytest.raises(ReportInputError) as ei:
        load_json_file(p)
    assert ei.value.line == 3 and str(ei.value).startswith(f"{p}:3: not valid JSON")
    with pytest.raises(ReportInputError, match="file not found"):
        load_json_file(tmp_path / "missing.json")


def test_package_srdf_lookup(tmp_path):
    (tmp_path / "config").mkdir()
    with pytest.raises(ReportInputError, match="no config/\\*.srdf"):
        find_package_srdf(tmp_path, "demo_arm")
    (tmp_path / "config" / "other.srdf").write_text("<robot/>")
    assert find_package_srdf(tmp_path, "demo_arm").name == "other.srdf"  # the only one
    (tmp_path / "config" / "third.srdf").write_text("<robot/>")
    with pytest.raises(ReportInputError, match="several SRDFs"):
        find_package_srdf(tmp_path, "demo_arm")
    (tmp_path / "config" / "demo_arm.srdf").write_text("<robot/>")
    assert find_package_srdf(tmp_path, "demo_arm").name == "demo_arm.srdf"
