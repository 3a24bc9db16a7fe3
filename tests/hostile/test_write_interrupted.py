"""A ``generate`` killed with SIGKILL part-way through writing its files: the next run takes what
the killed run wrote for its own (journal), never for a user's edit; a real edit is still kept."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import textwrap

import pytest
from hostile_write_helpers import assert_no_traceback, description_package, env

from setup_assist.cli import main

#: A child that runs ``generate`` and SIGKILLs itself right after it wrote the file named
#: ``argv[1]`` (a real kill: no handler, no cleanup, the manifest never written).
_KILLED_GENERATE = textwrap.dedent(
    """
    import os, signal, sys
    from pathlib import Path
    import setup_assist.emit.write as w
    real = w.write_bytes_atomic
    def write_then_die(path, data, **kw):
        real(path, data, **kw)
        if Path(path).name == sys.argv[1]:
            os.kill(os.getpid(), signal.SIGKILL)
    w.write_bytes_atomic = write_then_die
    from setup_assist.cli import main
    sys.exit(main(sys.argv[2:]))
    """
)


def _killed_generate(urdf, pkg, after: str, epoch: str) -> None:
    mpath = pkg / ".setup_assist_manifest.json"
    before = mpath.read_bytes() if mpath.exists() else None
    p = subprocess.run(
        [sys.executable, "-c", _KILLED_GENERATE, after, "generate", str(urdf), "-o", str(pkg), "--samples", "200", "-q"],
        capture_output=True,
        text=True,
        timeout=300,
        env=env(SOURCE_DATE_EPOCH=epoch),
    )
    assert p.returncode == -signal.SIGKILL, (p.returncode, p.stderr)
    assert (mpath.read_bytes() if mpath.exists() else None) == before  # killed before the manifest


def _generate(urdf, pkg, capsys, monkeypatch, epoch: str, *extra: str) -> dict:
    monkeypatch.setenv("SOURCE_DATE_EPOCH", epoch)
    rc = main(["generate", str(urdf), "-o", str(pkg), "--samples", "200", "-q", "--json", "-", *extra])
    out, err = capsys.readouterr()
    assert_no_traceback(err)
    assert rc == 0, err
    return json.loads(out)


def _actions(report: dict) -> dict[str, str]:
    return {a["path"]: a["action"] for a in report["files"]}


def _news(pkg) -> list[str]:
    return sorted(str(p.relative_to(pkg)) for p in pkg.rglob("*.new"))


def test_a_killed_first_run_is_not_taken_for_user_edits(tmp_path, capsys, monkeypatch):
    urdf = description_package(tmp_path / "src")
    pkg = tmp_path / "pkg"
    _killed_generate(urdf, pkg, ".setup_assistant", "1000")  # every file but the manifest
    assert "generated_timestamp: 1000" in (pkg / ".setup_assistant").read_text()
    rep = _generate(urdf, pkg, capsys, monkeypatch, "2000")  # a later run: another timestamp
    acts = _actions(rep)
    assert "kept" not in acts.values(), acts
    assert acts[".setup_assistant"] == "updated" and _news(pkg) == []
    assert "generated_timestamp: 2000" in (pkg / ".setup_assistant").read_text()
    assert not (pkg / ".setup_assist_journal.json").exists()
    # the next complete run finds the manifest: everything unchanged
    again = _actions(_generate(urdf, pkg, capsys, monkeypatch, "2000"))
    assert set(again.values()) == {"unchanged"}, again


def test_a_killed_regeneration_then_a_user_edit_is_still_kept(tmp_path, capsys, monkeypatch):
    urdf = description_package(tmp_path / "src")
    pkg = tmp_path / "pkg"
    _generate(urdf, pkg, capsys, monkeypatch, "1000")
    urdf.write_text(urdf.read_text().replace('velocity="1"', 'velocity="2"'))  # the robot changed
    _killed_generate(urdf, pkg, ".setup_assistant", "1500")  # its regeneration killed
    limits = pkg / "config" / "joint_limits.yaml"
    assert "max_velocity: 2" in limits.read_text()  # written by the killed run
    # the user edits a file the killed run wrote and one it left alone, then runs again
    kin = pkg / "config" / "kinematics.yaml"
    edits = {limits: limits.read_text() + "# my limits\n", kin: kin.read_text() + "# my edit\n"}
    for f, text in edits.items():
        f.write_text(text)
    acts = _actions(_generate(urdf, pkg, capsys, monkeypatch, "2000"))
    assert sorted(p for p, a in acts.items() if a == "kept") == ["config/joint_limits.yaml", "config/kinematics.yaml"], acts
    assert all(f.read_text() == text for f, text in edits.items())
    assert _news(pkg) == ["config/joint_limits.yaml.new", "config/kinematics.yaml.new"]
    assert acts[".setup_assistant"] == "updated"
    assert "generated_timestamp: 2000" in (pkg / ".setup_assistant").read_text()


@pytest.mark.parametrize("section", ["files", "pending_new"])
def test_a_journal_naming_files_outside_never_touches_them(tmp_path, capsys, monkeypatch, section):
    """The journal is untrusted like the manifest: paths outside the package are ignored."""
    from setup_assist.fileio import sha256_file

    urdf = description_package(tmp_path / "src")
    pkg = tmp_path / "ws" / "pkg"
    _generate(urdf, pkg, capsys, monkeypatch, "1000")
    victim = tmp_path / "outside" / "victim.txt"
    victim.parent.mkdir()
    victim.write_text("precious\n")
    h = sha256_file(victim)
    journal = {section: {"../../outside/victim.txt": [h], str(victim): [h], "config/../../../outside/victim.txt": [h]}}
    (pkg / ".setup_assist_journal.json").write_text(json.dumps(journal))
    _generate(urdf, pkg, capsys, monkeypatch, "1000")
    assert victim.read_text() == "precious\n"
    assert not (pkg / ".setup_assist_journal.json").exists()
