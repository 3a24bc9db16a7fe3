"""What stands at an output path: ``-``, ``/dev/stdout``, a FIFO, a character device, a
symlink, a directory; directory symlinks inside a package; OS errors (read-only, disk full,
a path under a file, a 300-character name). Exit 1 or 2 with the file named, never 3, and
nothing but the named output changes."""

from __future__ import annotations

import errno
import json
import os
import stat
import threading

import pytest
from hostile_write_helpers import assert_no_traceback, description_package, snapshot

from setup_assist.cli import main
from setup_assist.errors import OutputError
from setup_assist.fileio import write_bytes_atomic, write_output


@pytest.fixture
def robot(tmp_path):
    return description_package(tmp_path / "src")


def _collisions_json(robot, dest, capsys) -> tuple[int, str, str]:
    rc = main(["collisions", str(robot), "--samples", "200", "-q", "--json", str(dest)])
    out = capsys.readouterr()
    assert_no_traceback(out.err)
    return rc, out.out, out.err


# ---- special files and streams at user-named outputs -------------------------------------------


@pytest.mark.parametrize("dest", ["-", "/dev/stdout"])
def test_stdout_names_write_the_json_to_stdout_only(robot, capsys, dest):
    rc, out, err = _collisions_json(robot, dest, capsys)
    assert rc == 0, err
    assert json.loads(out)["samples"] == 200  # nothing but the JSON on stdout


def test_a_character_device_is_written_into_never_replaced(robot, tmp_path, capsys):
    null = tmp_path / "null"
    os.mknod(null, stat.S_IFCHR | 0o666, os.makedev(1, 3))  # a /dev/null of our own (we run as root)
    rc, _, err = _collisions_json(robot, null, capsys)
    assert rc == 0, err
    assert stat.S_ISCHR(os.lstat(null).st_mode)


def test_a_fifo_is_written_into_never_replaced(robot, tmp_path, capsys):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    got = []
    reader = threading.Thread(target=lambda: got.append(open(fifo, "rb").read()))  # noqa: SIM115
    reader.start()
    rc, _, err = _collisions_json(robot, fifo, capsys)
    reader.join(30)
    assert rc == 0, err
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    assert json.loads(got[0])["samples"] == 200


def test_a_symlink_gets_its_referent_written_and_stays_a_link(robot, tmp_path, capsys):
    (tmp_path / "reports").mkdir()
    target = tmp_path / "reports" / "r.json"
    target.write_text("old")
    link = tmp_path / "latest.json"
    link.symlink_to(target)
    rc, _, err = _collisions_json(robot, link, capsys)
    assert rc == 0, err
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert json.loads(target.read_text())["samples"] == 200
    dangling = tmp_path / "dangling.json"
    dangling.symlink_to(tmp_path / "reports" / "new.json")
    assert _collisions_json(robot, dangling, capsys)[0] == 0
    assert dangling.is_symlink() and json.loads((tmp_path / "reports" / "new.json").read_text())


def test_a_directory_at_the_output_is_refused(robot, tmp_path, capsys):
    (tmp_path / "d").mkdir()
    rc, _, err = _collisions_json(robot, tmp_path / "d", capsys)
    assert rc == 2 and "a directory is in the way" in err and str(tmp_path / "d") in err
    assert (tmp_path / "d").is_dir()


@pytest.mark.parametrize("flag", ["--json", "--report", "-o"])
def test_every_user_named_output_goes_through_the_same_rules(robot, tmp_path, capsys, flag):
    fifo_like = tmp_path / "null"
    os.mknod(fifo_like, stat.S_IFCHR | 0o666, os.makedev(1, 3))
    rc = main(["collisions", str(robot), "--samples", "200", "-q", flag, str(fifo_like)])
    err = capsys.readouterr().err
    assert_no_traceback(err)
    assert rc == 0, err
    assert stat.S_ISCHR(os.lstat(fifo_like).st_mode)


# ---- OS errors --------------------------------------------------------------------------------


def test_output_under_a_file_or_too_long_is_a_usage_error(robot, tmp_path, capsys):
    (tmp_path / "afile").write_text("x")
    rc, _, err = _collisions_json(robot, tmp_path / "afile" / "r.json", capsys)
    assert rc == 2 and "not a directory" in err
    rc, _, err = _collisions_json(robot, tmp_path / ("a" * 300 + ".json"), capsys)
    assert rc == 2 and "too long" in err
    rc = main(["generate", str(robot), "-o", str(tmp_path / "afile" / "pkg"), "--samples", "200", "-q"])
    assert rc == 2 and "not a directory" in capsys.readouterr().err
    assert (tmp_path / "afile").read_text() == "x"


def test_a_robot_name_at_the_file_name_limit_still_writes(tmp_path, capsys):
    """A 230-byte name: the temp file beside it must not exceed NAME_MAX either."""
    urdf = description_package(tmp_path / "src", robot="r" * 230)
    rc = main(["generate", str(urdf), "-o", str(tmp_path / "pkg"), "--samples", "200", "-q"])
    err = capsys.readouterr().err
    assert rc == 0, err
    assert (tmp_path / "pkg" / "config" / ("r" * 230 + ".srdf")).is_file()


@pytest.mark.parametrize(
    ("err_no", "code", "words"),
    [(errno.ENOSPC, 1, "no space left"), (errno.EROFS, 2, "read-only"), (errno.EACCES, 2, "permission denied")],
)
def test_os_errors_while_writing_a_package_are_clear(robot, tmp_path, capsys, monkeypatch, err_no, code, words):
    pkg = tmp_path / "pkg"
    assert main(["generate", str(robot), "-o", str(pkg), "--samples", "200", "-q"]) == 0
    before = snapshot(pkg)
    capsys.readouterr()
    real_write = os.write

    def failing_write(fd, data):
        if err_no == errno.ENOSPC:
            raise OSError(err_no, os.strerror(err_no))
        return real_write(fd, data)

    def failing_mkstemp(*a, **k):
        raise OSError(err_no, os.strerror(err_no), k.get("dir"))

    if err_no == errno.ENOSPC:
        monkeypatch.setattr(os, "write", failing_write)
    else:
        monkeypatch.setattr("setup_assist.fileio.tempfile.mkstemp", failing_mkstemp)
    rc = main(["generate", str(robot), "-o", str(pkg), "--samples", "200", "-q", "--seed", "1", "--force"])
    err = capsys.readouterr().err
    monkeypatch.undo()
    assert_no_traceback(err)
    assert rc == code, err
    assert words in err and "cannot write" in err
    assert snapshot(pkg) == before  # the failed write left no temp file and changed nothing


def test_enospc_on_a_user_output_keeps_the_old_file(robot, tmp_path, capsys, monkeypatch):
    dest = tmp_path / "r.json"
    dest.write_text("old")

    def failing_write(fd, data):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "write", failing_write)
    with pytest.raises(OutputError, match="no space left") as e:
        write_output(dest, "new")
    monkeypatch.undo()
    assert e.value.exit_code == 1
    assert dest.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["r.json", "src"]


def test_an_os_error_escaping_a_stage_is_mapped_not_internal(robot, capsys, monkeypatch):
    import setup_assist.commands.collisions as cmd

    def boom(args):
        raise OSError(errno.EROFS, "Read-only file system", "/somewhere/file")

    monkeypatch.setattr(cmd, "run", boom)  # main() builds its parser, and so binds run(), per call
    rc = main(["collisions", str(robot), "-q"])
    err = capsys.readouterr().err
    assert rc == 2 and "/somewhere/file" in err and "Read-only" in err
    assert_no_traceback(err)

    def bug(args):
        raise OSError(errno.EBADF, "Bad file descriptor")  # not the environment's: still our bug

    monkeypatch.setattr(cmd, "run", bug)
    assert main(["collisions", str(robot), "-q"]) == 3
    capsys.readouterr()


# ---- inside a package: directory symlinks, special files --------------------------------------


def test_a_config_symlink_out_of_the_package_is_refused(robot, tmp_path, capsys):
    pkg = tmp_path / "pkg"
    assert main(["generate", str(robot), "-o", str(pkg), "--samples", "200", "-q"]) == 0
    elsewhere = tmp_path / "elsewhere"
    (pkg / "config").rename(elsewhere)
    (pkg / "config").symlink_to(elsewhere)
    before = snapshot(elsewhere)
    capsys.readouterr()
    rc = main(["generate", str(robot), "-o", str(pkg), "--samples", "200", "-q", "--seed", "3", "--force"])
    err = capsys.readouterr().err
    assert_no_traceback(err)
    assert rc == 1 and "outside" in err and "config" in err
    assert snapshot(elsewhere) == before


def test_a_symlink_that_stays_inside_the_package_is_followed(robot, tmp_path, capsys):
    pkg = tmp_path / "pkg"
    assert main(["generate", str(robot), "-o", str(pkg), "--samples", "200", "-q"]) == 0
    (pkg / "config").rename(pkg / "config_real")
    (pkg / "config").symlink_to("config_real")
    rc = main(["generate", str(robot), "-o", str(pkg), "--samples", "200", "-q", "--seed", "3"])
    err = capsys.readouterr().err
    assert rc == 0, err
    assert (pkg / "config").is_symlink()
    assert (
        main(["validate", str(pkg), "--no-dynamic", "-q", "--package-path", f"rdesc={tmp_path / 'src' / 'rdesc'}"]) == 0
    )


def test_a_fifo_inside_the_package_is_refused_not_read(robot, tmp_path, capsys):
    pkg = tmp_path / "pkg"
    assert main(["generate", str(robot), "-o", str(pkg), "--samples", "200", "-q"]) == 0
    (pkg / "config" / "kinematics.yaml").unlink()
    os.mkfifo(pkg / "config" / "kinematics.yaml")  # hashing it would block forever
    capsys.readouterr()
    rc = main(["generate", str(robot), "-o", str(pkg), "--samples", "200", "-q"])
    err = capsys.readouterr().err
    assert_no_traceback(err)
    assert rc == 1 and "not a regular file" in err and "kinematics.yaml" in err
    assert stat.S_ISFIFO(os.lstat(pkg / "config" / "kinematics.yaml").st_mode)


def test_write_bytes_atomic_within_refuses_outside(tmp_path):
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "out").symlink_to(tmp_path)
    with pytest.raises(OutputError, match="outside"):
        write_bytes_atomic(tmp_path / "pkg" / "out" / "x", b"x", within=tmp_path / "pkg")
    assert not (tmp_path / "x").exists()


def test_missing_inputs_named_by_options_are_usage_errors(robot, tmp_path, capsys):
    pkg = tmp_path / "pkg"
    assert main(["generate", str(robot), "-o", str(pkg), "--samples", "200", "-q"]) == 0
    capsys.readouterr()
    cases = [
        ["generate", str(robot), "-o", str(tmp_path / "p2"), "--spec", str(tmp_path / "missing.yaml")],
        ["collisions", str(robot), "--srdf", str(tmp_path / "missing.srdf")],
        ["collisions", str(robot), "--geometry", "decomposed", "--decomposition-dir", str(tmp_path / "nodir")],
        ["plan", str(pkg), "--group", "arm", "--goal", "home", "--scene", str(tmp_path / "missing.scene")],
        ["generate", str(robot), "-o", str(tmp_path / "p2"), "--spec", str(tmp_path)],  # a directory
    ]
    for argv in cases:
        rc = main([*argv, "-q"])
        err = capsys.readouterr().err
        assert_no_traceback(err)
        assert rc == 2, (argv, err)
        assert "not found" in err or "is a directory" in err, err
    assert not (tmp_path / "p2").exists()
