"""Commands working together: --report on generate/audit/collisions, plan refusals, generate + validate."""

from __future__ import annotations

from lxml import html

from setup_assist.cli import main


def _cells(path) -> int:
    doc = html.fromstring(path.read_bytes())
    return len(doc.xpath('//svg//*[contains(concat(" ", normalize-space(@class), " "), " cell ")]'))


def test_generate_report(tmp_path, demo_xacro, demo_model):
    rep = tmp_path / "r.html"
    rc = main(
        ["generate", str(demo_xacro), "-o", str(tmp_path / "pkg"), "--samples", "2000", "-q", "--report", str(rep)]
    )
    assert rc == 0
    n = len(demo_model.collision_links)
    assert _cells(rep) == n * (n - 1) // 2
    assert "demo_arm" in rep.read_text()


def test_audit_report(tmp_path, demo_xacro, demo_model):
    pkg = tmp_path / "pkg"
    assert main(["generate", str(demo_xacro), "-o", str(pkg), "--samples", "2000", "-q"]) == 0
    rep = tmp_path / "a.html"
    rc = main(["audit", str(demo_xacro), str(pkg), "--samples", "2000", "--budget-s", "5", "-q", "--report", str(rep)])
    assert rc in (0, 1)
    text = rep.read_text()
    n = len(demo_model.collision_links)
    assert _cells(rep) == n * (n - 1) // 2 and "confirmed" in text


def test_collisions_report_and_reasonless_notice(tmp_path, erd, capsys):
    r = erd("ur5")  # its SRDF has no reason attributes
    rep = tmp_path / "c.html"
    out = tmp_path / "ur5.srdf"
    rc = main(
        [
            "collisions",
            str(r.urdf),
            "--package-path",
            str(r.share),
            "--srdf",
            str(r.srdf),
            "-o",
            str(out),
            "--samples",
            "2000",
            "-q",
            "--report",
            str(rep),
        ]
    )
    assert rc == 0
    err = capsys.readouterr().err
    assert "srdf-no-reason" in err and f"{r.srdf}:" in err
    assert _cells(rep) == 8 * 7 // 2  # ur5 has 8 links with collision geometry


def test_plan_refuses_a_start_inside_an_obstacle_before_ik(tmp_path, demo_xacro, capsys):
    pkg = tmp_path / "pkg"
    assert main(["generate", str(demo_xacro), "-o", str(pkg), "--samples", "1000", "-q"]) == 0
    scene = tmp_path / "scene.yaml"
    scene.write_text("- name: crate\n  type: box\n  size: [0.5, 0.5, 0.5]\n  pose: [0, 0, 0.3, 0, 0, 0, 1]\n")
    capsys.readouterr()
    rc = main(
        ["plan", str(pkg), "--package-path", str(demo_xacro.parents[2]), "--group", "arm",
         "--goal-pose", "0.4,0.0,0.5,0,0,0,1", "--scene", str(scene), "-q"]
    )  # fmt: skip
    err = capsys.readouterr().err
    assert rc == 1 and "start state is inside world object(s) 'crate'" in err
