"""The HTML page, parsed with lxml: matrix cells, table rows, pictures, self-containment, determinism."""

from __future__ import annotations

import base64
import struct

import pytest
import report_scenario as scenario
from lxml import html as lhtml

from setup_assist.report import ReportOptions, render_report
from setup_assist.report.matrix_svg import COLORS
from setup_assist.srdf import parse_srdf

STAMP = "TIMESTAMP-2031-07-04"


def _panda_html(case, **opts) -> str:
    return render_report(
        case["model"],
        srdf=parse_srdf(case["srdf_path"]),
        acm=case["acm"],
        audit=case["audit"],
        options=ReportOptions(**opts),
    )


@pytest.fixture(scope="module")
def panda_html(panda_case) -> str:
    return _panda_html(panda_case, timestamp=STAMP)


def _png_size(uri: str) -> tuple[int, int]:
    assert uri.startswith("data:image/png;base64,")
    png = base64.b64decode(uri.split(",", 1)[1])
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and png[12:16] == b"IHDR"
    return struct.unpack(">II", png[16:24])


def _key(a: str, b: str) -> tuple[str, str]:
    return (a, b) if a < b else (b, a)


def test_matrix_has_one_cell_per_pair_linked_to_its_row(panda_html, panda_case):
    doc = lhtml.fromstring(panda_html)
    n = len(panda_case["model"].collision_links)
    (svg,) = doc.xpath("//svg[@id='matrix-svg']")
    cells = svg.xpath(".//rect[contains(concat(' ', @class, ' '), ' cell ')]")
    assert len(cells) == n * (n - 1) // 2 == 55
    rows = doc.xpath("//table[@id='pairs-table']/tbody/tr")
    assert len(rows) == len(cells)
    row_ids = {r.get("id") for r in rows}
    srdf = {d.key: d.reason for d in parse_srdf(panda_case["srdf_path"]).disabled}
    for rect in cells:
        href = rect.getparent().get("href")
        assert href[1:] in row_ids
        k = _key(rect.get("data-link1"), rect.get("data-link2"))
        reason = srdf.get(k)
        assert rect.get("fill") == COLORS[reason or "enabled"]
        (title,) = rect.xpath("title")
        assert title.text.startswith(f"{rect.get('data-link1')} \u00d7 {rect.get('data-link2')}")
        assert ("reason: " + reason) in title.text if reason else "enabled" in title.text
        assert "collisions: " in title.text  # the ACM JSON counts are on hover


def test_unsafe_entries_stand_out(panda_html, panda_case):
    doc = lhtml.fromstring(panda_html)
    unsafe_cells = doc.xpath("//svg//rect[contains(@class, 's-unsafe')]")
    assert sorted(_key(r.get("data-link1"), r.get("data-link2")) for r in unsafe_cells) == sorted(panda_case["planted"])
    for r in unsafe_cells:
        assert r.get("stroke") == "#d00000" and "audit: unsafe" in r.xpath("title")[0].text
    # entries the audit says hide collisions elsewhere (Default pairs of panda) are marked too
    hides = doc.xpath("//svg//rect[contains(@class, 's-hides')]")
    assert hides  # the reference Default pairs collide elsewhere
    assert len(doc.xpath("//svg//text[@class='mark']")) == len(unsafe_cells) + len(hides)
    assert len(doc.xpath("//table[@id='pairs-table']/tbody/tr[contains(@class, 's-unsafe')]")) == 2
    assert len(doc.xpath("//section[@id='attention']//li")) == 2 + len(hides)
    assert doc.xpath("//div[@id='card-unsafe']/div[@class='v']")[0].text == "2"
    assert doc.xpath("//div[@id='card-pairs']/div[@class='v']")[0].text == "55"


def test_pictures_of_unsafe_pairs_carry_the_witness(panda_html, panda_case):
    doc = lhtml.fromstring(panda_html)
    figs = doc.xpath("//figure[contains(@class, 'pair')]")
    model = panda_case["model"]
    witnesses = {
        _key(e["link1"], e["link2"]): e["witness"] for e in panda_case["audit"]["entries"] if e["verdict"] == "unsafe"
    }
    n_default = sum(d.reason == "Default" for d in parse_srdf(panda_case["srdf_path"]).disabled)
    assert len(figs) == len(witnesses) + min(2, n_default)  # unsafe first, then sampled Default pairs
    for f in figs[: len(witnesses)]:
        assert "bad" in f.get("class")
        k = _key(*(s.text for s in f.xpath(".//figcaption/span[@class='l1' or @class='l2']")))
        values = {tr[0].text: float(tr[1].text) for tr in f.xpath(".//table[@class='joints']/tbody/tr")}
        assert list(values) == list(model.active_joint_names)
        assert values == pytest.approx(witnesses[k], abs=0.0)  # repr() round-trips exactly
        cli = f.xpath(".//code[@class='joints-cli']")[0].text
        assert dict((kv.split("=")[0], float(kv.split("=")[1])) for kv in cli.split(",")) == values
    for f in figs:
        (img,) = f.xpath(".//img")
        assert _png_size(img.get("src")) == (int(img.get("width")), int(img.get("height"))) == (760, 380)


def test_page_is_self_contained(panda_html):
    doc = lhtml.fromstring(panda_html)
    assert not doc.xpath("//link") and not doc.xpath("//script[@src]") and not doc.xpath("//iframe")
    for el in doc.xpath("//*[@src or @href]"):
        ref = el.get("src") or el.get("href")
        assert ref.startswith(("#", "data:")), ref
    css = "".join(doc.xpath("//style/text()"))
    assert "@import" not in css and "url(" not in css
    assert "http://" not in panda_html.replace("http://www.w3.org/2000/svg", "") and "https://" not in panda_html


def test_same_inputs_give_identical_bytes_and_the_only_timestamp_is_in_the_summary_line(panda_html, panda_case):
    assert _panda_html(panda_case, timestamp=STAMP) == panda_html
    assert panda_html.count(STAMP) == 1
    doc = lhtml.fromstring(panda_html)
    assert STAMP in doc.xpath("//p[@id='generated']")[0].text
    untimed = _panda_html(panda_case, pictures=False)
    assert STAMP not in untimed and "Generated by setup-assist" in untimed
    assert "data:image/png" not in untimed and not lhtml.fromstring(untimed).xpath("//figure")


def test_srdf_only_report(erd, erd_model):
    """No collision stage output at all: the reasons come from the SRDF; Default pairs drawn at the default state."""
    model = erd_model("panda")
    srdf = parse_srdf(erd("panda").srdf)
    page = render_report(model, srdf=srdf, options=ReportOptions(examples_per_reason=1))
    doc = lhtml.fromstring(page)
    assert len(doc.xpath("//svg//rect[contains(@class, 'cell')]")) == 55
    assert not doc.xpath("//section[@id='attention']")
    (fig,) = doc.xpath("//figure")
    assert "Default" in fig.text_content() and "default state" in fig.text_content()
    origins = {td.text for td in fig.xpath(".//table[@class='joints']/tbody/tr/td[3]")}
    assert origins == {"default state"}
    assert doc.xpath("//table[@id='runinfo']/tbody/tr/td")[0].text.startswith("(no collision matrix")


def test_bundled_robot_with_decomposition_and_a_near_miss(demo_model, demo_acm, demo_decomposition):
    d0 = demo_acm
    never = next(p for p in d0["pairs"] if p["reason"] == "Never")
    closest = dict(zip(demo_model.active_joint_names, [0.1] * len(demo_model.active_joint_names)))
    audit = scenario.with_near_miss(
        {"entries": [dict(never, verdict="confirmed", min_distance=0.05)], "samples": 1000, "seed": 3},
        never["link1"],
        never["link2"],
        closest,
        0.002,
    )
    page = render_report(
        demo_model,
        acm=d0,
        audit=audit,
        decomposition=demo_decomposition,
        options=ReportOptions(examples_per_reason=0),
    )
    doc = lhtml.fromstring(page)
    n = len(demo_model.collision_links)
    assert len(doc.xpath("//svg//rect[contains(@class, 'cell')]")) == n * (n - 1) // 2
    (cell,) = doc.xpath("//svg//rect[contains(@class, 's-near_miss')]")
    assert "audit: near_miss, min distance 0.002 m" in cell.xpath("title")[0].text
    (fig,) = doc.xpath("//figure")
    assert "warn" in fig.get("class") and "near miss" in fig.text_content()
    values = [float(td.text) for td in fig.xpath(".//table[@class='joints']/tbody/tr/td[2]")]
    assert values == [0.1] * len(demo_model.active_joint_names)
    rows = doc.xpath("//table[@id='decomposition-table']/tbody/tr")
    links = list(dict.fromkeys(e["link"] for e in demo_decomposition["elements"]))
    assert [r[0].text for r in rows] == links
    for r in rows:
        els = [e for e in demo_decomposition["elements"] if e["link"] == r[0].text]
        assert int(r[2].text) == sum(e["pieces"] for e in els)
        ratio = sum(e["union_volume"] for e in els) / sum(e["hull_volume"] for e in els)
        assert float(r[5].text) == pytest.approx(ratio, abs=5e-4)


def test_names_are_escaped(tmp_path):
    """Link names with markup characters cannot break the page."""
    from setup_assist.model import load_robot

    urdf = tmp_path / "odd.urdf"
    box = '<collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision>'
    urdf.write_text(
        f"""<?xml version="1.0"?>
<robot name="odd&lt;bot&gt;">
  <link name="base">{box}</link>
  <link name="a&lt;script&gt;x">{box}</link>
  <link name="b&amp;&quot;c">{box}</link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a&lt;script&gt;x"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="a&lt;script&gt;x"/><child link="b&amp;&quot;c"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
"""
    )
    model = load_robot(urdf)
    acm = {
        "samples": 10,
        "pairs": [
            {"link1": "a<script>x", "link2": 'b&"c', "reason": "Adjacent", "collisions": 0, "samples": 0},
            {"link1": "a<script>x", "link2": "base", "reason": "Adjacent", "collisions": 0, "samples": 0},
            {"link1": 'b&"c', "link2": "base", "reason": "Default", "collisions": 0, "samples": 0},
        ],
    }
    page = render_report(model, acm=acm, options=ReportOptions(examples_per_reason=1))
    doc = lhtml.fromstring(page)
    assert len(doc.xpath("//script")) == 1  # only ours
    assert doc.xpath("//h1")[0].text == "Collision report: odd<bot>"
    assert {r.get("data-link1") for r in doc.xpath("//svg//rect[contains(@class, 'cell')]")} >= {"a<script>x"}
    labels = doc.xpath("//svg//text[@class='row-label']/text()")
    assert labels == ["base", "a<script>x", 'b&"c']
    assert len(doc.xpath("//figure")) == 1


def test_result_objects_of_the_stages_are_accepted(demo_model):
    """Commands wiring ``--report`` may pass their result objects instead of JSON dicts."""
    from setup_assist.audit import AuditOptions, audit_srdf
    from setup_assist.collision import CollisionOptions, compute_collision_matrix
    from setup_assist.report.inputs import parse_acm, parse_audit
    from setup_assist.srdf import Srdf

    matrix = compute_collision_matrix(demo_model, CollisionOptions(samples=300, seed=1, jobs=1))
    assert parse_acm(matrix) == parse_acm(matrix.to_json())
    srdf = Srdf(robot_name="demo_arm", disabled=_disabled_pairs(matrix))
    rep = audit_srdf(demo_model, srdf, AuditOptions(samples=300, seed=1, jobs=1, restarts=0, max_iter=1, budget_s=5.0))
    run = parse_audit(rep)
    assert [(e.link1, e.link2, e.verdict) for e in run.entries] == [(e.link1, e.link2, e.verdict) for e in rep.entries]
    page = render_report(demo_model, srdf=srdf, acm=matrix, audit=rep, options=ReportOptions(pictures=False))
    assert len(lhtml.fromstring(page).xpath("//table[@id='pairs-table']/tbody/tr")) == len(matrix.pairs)


def _disabled_pairs(matrix):
    from setup_assist.srdf import DisabledPair

    return tuple(DisabledPair(a, b, r) for a, b, r in matrix.disabled)


def _chain_urdf(n: int) -> str:
    box = '<collision><geometry><box size="0.05 0.05 0.05"/></geometry></collision>'
    links = "".join(f'<link name="segment_number_{k}">{box}</link>' for k in range(n))
    joints = "".join(
        f'<joint name="j{k}" type="revolute"><parent link="segment_number_{k - 1}"/><child link="segment_number_{k}"/>'
        '<origin xyz="0 0 0.1"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
        for k in range(1, n)
    )
    return f'<?xml version="1.0"?><robot name="chain">{links}{joints}</robot>'


def test_large_matrix_labels_do_not_overlap(tmp_path):
    from setup_assist.model import load_robot

    urdf = tmp_path / "chain.urdf"
    urdf.write_text(_chain_urdf(40))
    page = render_report(load_robot(urdf), options=ReportOptions(pictures=False))
    doc = lhtml.fromstring(page)
    (svg,) = doc.xpath("//svg[@id='matrix-svg']")
    assert len(svg.xpath(".//rect[contains(@class, 'cell')]")) == 40 * 39 // 2
    ys = [float(t.get("y")) for t in svg.xpath(".//text[@class='row-label']")]
    pitch = min(b - a for a, b in zip(ys, ys[1:]))
    assert float(svg.get("font-size")) + 1 <= pitch
    rects = svg.xpath(".//rect[contains(@class, 'cell')]")
    right = max(float(r.get("x")) + float(r.get("width")) for r in rects)
    assert right <= float(svg.get("width"))  # the grid fits in the drawing
