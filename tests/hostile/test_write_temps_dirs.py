"""User-named outputs (``--json``, ``--junit``, ``--report``, ``-o x.srdf``) killed mid-write leave
``.NAME.XXXXXXXX.tmp``: the next run writing that output deletes ours, and only ours (exact
pattern, regular files, that directory, no symlinks, no live writer's). A ``generate`` refused
before it wrote anything leaves no empty output directory behind."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap

import pytest
from hostile_write_helpers import assert_no_traceback, description_package, env

from setup_assist.cli import main
from setup_assist.fileio import clean_stale_temps, output_lock, write_output

# ---- stale temp files of user-named outputs ---------------------------------------------------


def _ours_and_theirs(d, name):
    ours = [d / f".{name}.abcd1234.tmp", d / f".{name}.z_9yx8w7.tmp"]
    theirs = [
        d / f".{name}.tmp",  # not our pattern
        d / f".{name}.ABCD1234.tmp",  # mkstemp never uses capitals
        d / f".{name}.abc.tmp",  # 3 characters, not 8
        d / ".other.json.abcd1234.tmp",  # another output's
        d / f"{name}.abcd1234.tmp",  # no leading dot
    ]
    for p in ours + theirs:
        p.write_text("half written")
    return ours, theirs


@pytest.mark.parametrize("opt", ["--json", "-o", "--report"])
def test_the_next_run_deletes_the_stale_temps_of_its_output(tmp_path, capsys, opt):
    urdf = description_package(tmp_path / "src")
    out = tmp_path / "out"
    out.mkdir()
    name = {"--json": "acm.json", "-o": "r.srdf", "--report": "r.html"}[opt]
    ours, theirs = _ours_and_theirs(out, name)
    rc = main(["collisions", str(urdf), "--samples", "200", "-q", opt, str(out / name)])
    err = capsys.readouterr().err
    assert_no_traceback(err)
    assert rc == 0, err
    assert (out / name).is_file()
    assert [p.name for p in ours if p.exists()] == []
    assert all(p.read_text() == "half written" for p in theirs)


def test_validate_junit_deletes_its_stale_temps(arm_pkg, tmp_path, capsys):
    ours, theirs = _ours_and_theirs(tmp_path, "v.xml")
    rc = main(["validate", str(arm_pkg), "--no-dynamic", "-q", "--junit", str(tmp_path / "v.xml")])
    assert_no_traceback(capsys.readouterr().err)
    assert rc in (0, 1)
    assert (tmp_path / "v.xml").is_file()
    assert [p for p in ours if p.exists()] == [] and all(p.exists() for p in theirs)


def test_symlinks_directories_and_other_directories_are_never_touched(tmp_path):
    d, other = tmp_path / "d", tmp_path / "other"
    d.mkdir()
    other.mkdir()
    victim = other / "victim.txt"
    victim.write_text("keep")
    (d / ".o.json.abcd1234.tmp").symlink_to(victim)  # a link matching the pattern: not followed
    (d / ".o.json.efgh5678.tmp").mkdir()  # a directory matching the pattern
    (other / ".o.json.abcd1234.tmp").write_text("another directory's")
    write_output(d / "o.json", "{}\n")
    assert (d / ".o.json.abcd1234.tmp").is_symlink() and victim.read_text() == "keep"
    assert (d / ".o.json.efgh5678.tmp").is_dir()
    assert (other / ".o.json.abcd1234.tmp").exists()
    assert (d / "o.json").read_text() == "{}\n"


def test_a_symlinked_output_cleans_beside_its_referent(tmp_path):
    real = tmp_path / "real"
    real.mkdir()
    (real / "o.json").write_text("old")
    stale = real / ".o.json.abcd1234.tmp"
    stale.write_text("x")
    (tmp_path / "link.json").symlink_to(real / "o.json")
    write_output(tmp_path / "link.json", "new")
    assert (real / "o.json").read_text() == "new" and not stale.exists()


_WRITER = textwrap.dedent(
    """
    import sys, time
    from pathlib import Path
    from setup_assist.fileio import _locked_temp
    fd, tmp = _locked_temp(Path(sys.argv[1]))
    print(tmp, flush=True)
    time.sleep(60)
    """
)


def test_a_live_writers_temp_is_kept_and_a_sigkilled_ones_is_deleted(tmp_path):
    target = tmp_path / "o.json"
    p = subprocess.Popen([sys.executable, "-c", _WRITER, str(target)], stdout=subprocess.PIPE, text=True, env=env())
    try:
        tmp = p.stdout.readline().strip()
        assert os.path.basename(tmp).startswith(".o.json.") and os.path.exists(tmp)
        assert clean_stale_temps(tmp_path, ["o.json"]) == []  # held by a live writer
        write_output(target, "mine")
        assert os.path.exists(tmp) and target.read_text() == "mine"
        p.send_signal(signal.SIGKILL)
        p.wait(30)
        write_output(target, "again")  # the kernel dropped the dead writer's lock
        assert not os.path.exists(tmp) and target.read_text() == "again"
    finally:
        if p.poll() is None:
            p.kill()
            p.wait(30)


# ---- no empty output directory after a refused generate ---------------------------------------


def _bad_spec(tmp_path):
    spec = tmp_path / "spec.yaml"
    spec.write_text("groups:\n  - name: arm\n    chain: [base, nolink]\n")
    return spec


def test_a_refused_generate_leaves_no_directory_it_created(tmp_path, capsys):
    urdf = description_package(tmp_path / "src")
    out = tmp_path / "new" / "deeper" / "pkg"
    rc = main(["generate", str(urdf), "-o", str(out), "--spec", str(_bad_spec(tmp_path)), "-q"])
    err = capsys.readouterr().err
    assert_no_traceback(err)
    assert rc == 1, err
    assert "nolink" in err
    assert not (tmp_path / "new").exists()  # neither the package nor the parents made for it


def test_a_refused_generate_keeps_directories_that_existed(tmp_path, capsys):
    urdf = description_package(tmp_path / "src")
    parent = tmp_path / "ws"
    parent.mkdir()
    empty = tmp_path / "empty"
    empty.mkdir()
    for out in (parent / "a" / "pkg", empty):
        rc = main(["generate", str(urdf), "-o", str(out), "--spec", str(_bad_spec(tmp_path)), "-q"])
        assert rc == 1
    capsys.readouterr()
    assert parent.is_dir() and not (parent / "a").exists()
    assert empty.is_dir()  # it was there before: kept, although empty


def test_a_failure_after_writing_keeps_the_directory_and_what_is_in_it(tmp_path):
    out = tmp_path / "made"
    with pytest.raises(RuntimeError), output_lock(out):
        (out / "partial.txt").write_text("x")
        raise RuntimeError("late failure")
    assert (out / "partial.txt").read_text() == "x"


def test_a_successful_run_keeps_even_an_empty_directory(tmp_path):
    out = tmp_path / "a" / "b"
    with output_lock(out):
        pass
    assert out.is_dir()
