"""``setup-assist report`` in-process: files in, one HTML file out, errors as messages with exit codes."""

from __future__ import annotations

import pytest
from lxml import html as lhtml

from setup_assist.cli import main
from setup_assist.fileio import write_json_atomic


def test_report_from_files(panda_case, erd, tmp_path, capsys):
    c = panda_case
    out = tmp_path / "report.html"
    argv = [
        "report",
        str(erd("panda").urdf),
        "--package-path",
        str(erd("panda").share),
        "--srdf",
        str(c["srdf_path"]),
        "--acm-json",
        str(c["acm_path"]),
        "--audit-json",
        str(c["audit_path"]),
        "--examples",
        "0",
        "--no-timestamp",
        "-o",
        str(out),
    ]
    assert main(argv) == 0
    size = out.stat().st_size
    assert capsys.readouterr().out == f"wrote {out} ({size} bytes)\n"
    doc = lhtml.fromstring(out.read_text(encoding="utf-8"))
    assert len(doc.xpath("//svg//rect[contains(@class, 'cell')]")) == 55
    assert len(doc.xpath("//figure")) == 2  # the two unsafe entries
    roles = [tr[0].text for tr in doc.xpath("//table[@class='inputs']/tbody/tr")]
    assert roles == ["robot", "SRDF", "collision matrix", "audit"]
    first = out.read_bytes()
    assert main(argv) == 0 and out.read_bytes() == first  # byte-identical on a second run


def test_package_srdf_and_timestamp(demo_xacro, demo_acm, tmp_path, capsys, monkeypatch):
    pkg = tmp_path / "demo_arm_moveit_config"
    (pkg / "config").mkdir(parents=True)
    (pkg / "config" / "demo_arm.srdf").write_text(
        '<?xml version="1.0"?>\n<robot name="demo_arm">\n'
        '  <disable_collisions link1="base_link" link2="shoulder_link" reason="Adjacent"/>\n</robot>\n'
    )
    acm = tmp_path / "acm.json"
    write_json_atomic(acm, demo_acm)
    out = tmp_path / "r.html"
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1700000000")
    rc = main(
        [
            "report",
            str(demo_xacro),
            "--package",
            str(pkg),
            "--acm-json",
            str(acm),
            "--no-pictures",
            "-q",
            "-o",
            str(out),
        ]
    )
    assert rc == 0 and capsys.readouterr().out == ""
    doc = lhtml.fromstring(out.read_text(encoding="utf-8"))
    assert "on 2023-11-14 22:13 UTC." in doc.xpath("//p[@id='generated']")[0].text
    (cell,) = doc.xpath("//svg//rect[@data-link1='base_link'][@data-link2='shoulder_link']")
    assert "s-differs" not in cell.get("class") and "SRDF line 3" in cell.xpath("title")[0].text
    # the SRDF is the source of reasons: pairs it does not list are enabled even if the JSON disables them
    assert doc.xpath("//div[@id='card-disabled']/div[@class='v']")[0].text == "1"


def test_bad_inputs_are_messages_with_exit_codes(demo_xacro, tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text("{\n  oops\n}\n")
    out = tmp_path / "r.html"
    assert main(["report", str(demo_xacro), "--acm-json", str(bad), "-o", str(out)]) == 2
    assert capsys.readouterr().err.startswith(f"error: {bad}:2: not valid JSON")
    assert not out.exists()
    assert main(["report", str(demo_xacro), "--audit-json", str(tmp_path / "none.json"), "-o", str(out)]) == 2
    assert "none.json: file not found" in capsys.readouterr().err
    assert main(["report", str(demo_xacro), "--examples", "-1", "-o", str(out)]) == 2
    assert "--examples must be >= 0" in capsys.readouterr().err
    with pytest.raises(SystemExit) as ei:
        main(["report", str(demo_xacro), "--srdf", "a.srdf", "--package", "p", "-o", str(out)])
    assert ei.value.code == 2 and "not allowed with argument" in capsys.readouterr().err
