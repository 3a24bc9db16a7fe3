"""The report in headless Chromium: it renders (screenshot), its script runs (DOM after JS), sorting works.

Needs the Debian packages ``chromium`` and ``chromium-driver`` (``.ci/run`` installs them); the
tests are skipped with a message when no chromium binary is found.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest
from lxml import html as lhtml

from setup_assist.fileio import write_text_atomic
from setup_assist.report import ReportOptions, render_report
from setup_assist.srdf import parse_srdf

pytestmark = pytest.mark.browser

_CANDIDATES = ("chromium", "chromium-browser", "google-chrome", "chrome")


def _chromium() -> str:
    for name in _CANDIDATES:
        path = shutil.which(name)
        if path:
            return path
    pytest.skip(
        "headless Chromium not found (tried: " + ", ".join(_CANDIDATES) + "); install it with "
        "'apt-get install -y chromium chromium-driver' to run the browser tests"
    )


def _run(tmp: Path, *args: str) -> subprocess.CompletedProcess:
    cmd = [
        _chromium(),
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--no-first-run",
        "--hide-scrollbars",
        f"--user-data-dir={tmp / 'profile'}",
        *args,
    ]
    env = dict(os.environ, HOME=str(tmp))
    return subprocess.run(cmd, capture_output=True, text=True, timeout=90, env=env, check=False)


@pytest.fixture(scope="module")
def page(panda_case, tmp_path_factory) -> Path:
    _chromium()  # skip before building anything
    c = panda_case
    text = render_report(
        c["model"],
        srdf=parse_srdf(c["srdf_path"]),
        acm=c["acm"],
        audit=c["audit"],
        options=ReportOptions(examples_per_reason=1),
    )
    p = tmp_path_factory.mktemp("browser") / "report.html"
    write_text_atomic(p, text)
    return p


def test_screenshot_shows_the_matrix(page, tmp_path):
    from PIL import Image

    shot = tmp_path / "shot.png"
    r = _run(tmp_path, f"--screenshot={shot}", "--window-size=1400,1000", page.as_uri())
    assert shot.is_file(), r.stderr[-2000:]
    im = Image.open(shot).convert("RGB")
    assert im.size == (1400, 1000)
    colors = {rgb for _, rgb in im.getcolors(maxcolors=1 << 20)}
    # Never cells (#8cc98a), Adjacent cells (#9aa0a6) and the unsafe outline (#d00000) were painted
    assert {(0x8C, 0xC9, 0x8A), (0x9A, 0xA0, 0xA6), (0xD0, 0x00, 0x00)} <= colors


def test_dom_after_script_has_matrix_and_rows(page, tmp_path, panda_case):
    r = _run(tmp_path, "--dump-dom", page.as_uri())
    assert r.returncode == 0, r.stderr[-2000:]
    doc = lhtml.fromstring(r.stdout)
    assert "js" in doc.get("class", "").split()  # the script ran
    n = len(panda_case["model"].collision_links)
    assert (
        len(doc.xpath("//svg[@id='matrix-svg']//rect[contains(concat(' ', @class, ' '), ' cell ')]"))
        == n * (n - 1) // 2
    )
    assert len(doc.xpath("//table[@id='pairs-table']/tbody/tr")) == n * (n - 1) // 2
    assert len(doc.xpath("//svg//rect[contains(@class, 's-unsafe')]")) == 2


def test_clicking_a_header_sorts_the_table(page, tmp_path):
    """A copy of the page clicks the 'collisions' header twice at load; the DOM shows the rows sorted."""
    text = page.read_text(encoding="utf-8")
    doc = lhtml.fromstring(text)
    heads = [th.text_content().strip() for th in doc.xpath("//table[@id='pairs-table']/thead/tr/th")]
    col = heads.index("collisions") + 1
    click = (
        "<script>window.addEventListener('load', function () {"
        f"var th = document.querySelector('#pairs-table thead th:nth-child({col})'); th.click(); th.click();"
        "});</script>"
    )
    sorted_page = tmp_path / "sorted.html"
    write_text_atomic(sorted_page, text.replace("</body>", click + "</body>"))
    r = _run(tmp_path, "--dump-dom", sorted_page.as_uri())
    after = lhtml.fromstring(r.stdout)
    (th,) = after.xpath(f"//table[@id='pairs-table']/thead/tr/th[{col}]")
    assert th.get("aria-sort") == "descending"
    values = [int(td.get("data-v")) for td in after.xpath(f"//table[@id='pairs-table']/tbody/tr/td[{col}]")]
    assert len(values) == 55 and values == sorted(values, reverse=True) and values[0] > values[-1]
