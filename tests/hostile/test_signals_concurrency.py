"""A run killed mid-write leaves temp files: the next run deletes ours (and only ours).
Concurrent runs into one directory take turns (a lock on the directory): the manifest always
matches the files, and no spurious ``.new`` appears."""

from __future__ import annotations

import json
import subprocess
import sys

from hostile_write_helpers import assert_no_traceback, description_package, env, run_cli

from setup_assist.cli import main
from setup_assist.fileio import clean_stale_temps, output_lock, sha256_file


def test_next_run_deletes_the_temp_files_a_killed_run_left(tmp_path, capsys):
    urdf = description_package(tmp_path / "src")
    pkg = tmp_path / "pkg"
    assert main(["generate", str(urdf), "-o", str(pkg), "--samples", "200", "-q"]) == 0
    ours = [
        pkg / "config" / ".kinematics.yaml.k2j3h4g5.tmp",
        pkg / "config" / ".r.srdf.abcdefgh.tmp",
        pkg / "launch" / ".demo.launch.py.a1b2c3d4.tmp",
        pkg / "..setup_assist_manifest.json.zz_9yy8x.tmp",  # temp of the dot file
    ]
    theirs = [
        pkg / "config" / ".notes.txt.abcdefgh.tmp",  # a file we never write
        pkg / "config" / ".kinematics.yaml.tmp",  # not our pattern
        pkg / "config" / ".kinematics.yaml.ABCDEFGH.tmp",  # mkstemp never uses capitals
    ]
    for p in ours + theirs:
        p.write_text("half written")
    capsys.readouterr()
    assert main(["generate", str(urdf), "-o", str(pkg), "--samples", "200", "-q"]) == 0
    assert [p for p in ours if p.exists()] == []
    assert all(p.read_text() == "half written" for p in theirs)
    assert (
        main(["validate", str(pkg), "--no-dynamic", "-q", "--package-path", f"rdesc={tmp_path / 'src' / 'rdesc'}"]) == 0
    )


def test_clean_stale_temps_matches_long_names_by_their_truncation(tmp_path):
    name = "n" * 240 + ".srdf"
    tmp = tmp_path / ("." + "n" * 200 + ".abcdefgh.tmp")
    tmp.write_text("x")
    assert clean_stale_temps(tmp_path, [name]) == [tmp.name]


def test_a_second_run_waits_for_the_lock_then_gives_up(tmp_path):
    urdf = description_package(tmp_path / "src")
    pkg = tmp_path / "pkg"
    with output_lock(pkg):  # another run is writing
        r = run_cli("generate", urdf, "-o", pkg, "--samples", "200", "-q", SETUP_ASSIST_LOCK_TIMEOUT="1")
    assert_no_traceback(r.stderr)
    assert r.returncode == 1, r.stderr
    assert "waiting for another setup-assist run" in r.stderr and "still writing" in r.stderr
    assert not (pkg / "config").exists()  # it wrote nothing


def test_three_concurrent_generates_leave_a_consistent_package(tmp_path):
    urdf = description_package(tmp_path / "src")
    pkg = tmp_path / "pkg"
    procs = [
        subprocess.Popen(
            [sys.executable, "-m", "setup_assist", "generate", str(urdf), "-o", str(pkg), "--samples", "3000", "-q"],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=env(),
        )
        for _ in range(3)
    ]
    results = [(p.wait(timeout=300), p.stderr.read()) for p in procs]
    for p in procs:
        p.stdout.close()
        p.stderr.close()
    for rc, err in results:
        assert_no_traceback(err)
        assert rc == 0, err
    manifest = json.loads((pkg / ".setup_assist_manifest.json").read_text())
    assert manifest["pending_new"] == {}
    for rel, h in manifest["files"].items():
        assert sha256_file(pkg / rel) == h, rel
    on_disk = {str(p.relative_to(pkg)) for p in pkg.rglob("*") if p.is_file()}
    assert on_disk == set(manifest["files"]) | {".setup_assist_manifest.json"}  # no .new, no temp file
    r = run_cli("validate", pkg, "--no-dynamic", "-q", "--package-path", f"rdesc={tmp_path / 'src' / 'rdesc'}")
    assert r.returncode == 0, r.stdout + r.stderr
