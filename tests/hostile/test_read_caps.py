"""Capped reads: sizes checked before reading, FIFOs and devices refused unless named, never hashed."""

from __future__ import annotations

import os
import threading
from pathlib import Path

import pytest

from setup_assist import readers
from setup_assist.cli import main
from setup_assist.errors import InputNotFoundError, SetupAssistError
from setup_assist.fileio import NOT_A_FILE, sha256_file
from setup_assist.readers import InputTooLargeError, read_capped

ROBOT = """<?xml version="1.0"?>
<robot name="r">
  <link name="base"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="l1"><collision><geometry>{geom}</geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
"""

needs_fifo = pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs on this platform")


def _feed_fifo(path: Path, data: bytes) -> threading.Thread:
    def run() -> None:
        try:
            with open(path, "wb") as f:
                f.write(data)
        except BrokenPipeError:
            pass

    t = threading.Thread(target=run, daemon=True)
    t.start()
    return t


def test_regular_file_read_whole(tmp_path):
    p = tmp_path / "a.txt"
    p.write_bytes(b"hello\n")
    assert read_capped(p, what="text") == b"hello\n"


def test_oversized_file_refused_from_its_size_before_reading(tmp_path):
    p = tmp_path / "huge.urdf"
    with open(p, "wb") as f:  # sparse: 2 GiB of size, no disk used
        f.truncate(2 << 30)
    with pytest.raises(InputTooLargeError) as ei:
        read_capped(p, what="robot description file", kind="xml")
    # the message quotes the size from stat: nothing was read to find it
    assert f"is {2 << 30} bytes" in ei.value.message and "SETUP_ASSIST_READ_CAP_MB" in ei.value.message


def test_cap_can_be_raised_but_not_lowered_by_the_environment(monkeypatch):
    monkeypatch.setenv("SETUP_ASSIST_READ_CAP_MB", "1")
    assert readers.cap_for("xml") == readers.CAPS["xml"]  # never lower than the default
    monkeypatch.setenv("SETUP_ASSIST_READ_CAP_MB", "4096")
    assert readers.cap_for("xml") == 4096 * readers.MiB
    monkeypatch.setenv("SETUP_ASSIST_READ_CAP_MB", "lots")
    assert readers.cap_for("xml") == readers.CAPS["xml"]


def test_missing_and_directory_use_the_missing_error(tmp_path):
    with pytest.raises(InputNotFoundError, match="does not exist"):
        read_capped(tmp_path / "nope", what="robot description file", missing=InputNotFoundError)
    with pytest.raises(InputNotFoundError, match="is a directory"):
        read_capped(tmp_path, what="robot description file", missing=InputNotFoundError)


def test_device_refused_when_found_through_another_file():
    with pytest.raises(SetupAssistError, match="character device, not a regular file"):
        read_capped("/dev/zero", what="mesh", kind="mesh")


def test_named_device_is_read_only_up_to_the_cap(monkeypatch):
    monkeypatch.setitem(readers.CAPS, "text", 1 << 16)
    with pytest.raises(InputTooLargeError, match="endless stream"):
        read_capped("/dev/zero", what="input", named=True)  # would grow without limit


@needs_fifo
def test_fifo_refused_unless_named(tmp_path):
    fifo = tmp_path / "in.yaml"
    os.mkfifo(fifo)
    with pytest.raises(SetupAssistError, match="FIFO"):
        read_capped(fifo, what="YAML file", kind="yaml")  # returns at once: never opened for reading
    t = _feed_fifo(fifo, b"a: 1\n")
    assert read_capped(fifo, what="scene file", kind="yaml", named=True) == b"a: 1\n"
    t.join(5)


@needs_fifo
def test_urdf_named_as_a_fifo_loads(tmp_path, capsys):
    fifo = tmp_path / "robot.urdf"
    os.mkfifo(fifo)
    t = _feed_fifo(fifo, ROBOT.format(geom='<sphere radius="0.1"/>').encode())
    assert main(["inspect", str(fifo), "--json"]) == 0
    t.join(5)
    import json

    assert [j["name"] for j in json.loads(capsys.readouterr().out)["active_joints"]] == ["j1"]


@needs_fifo
@pytest.mark.parametrize("target", ["fifo", "/dev/zero", "/dev/urandom"])
def test_mesh_that_is_a_fifo_or_device_is_a_clear_error(tmp_path, capsys, target):
    mesh = tmp_path / "part.stl"
    if target == "fifo":
        os.mkfifo(mesh)
    else:
        mesh.symlink_to(target)
    urdf = tmp_path / "robot.urdf"
    urdf.write_text(ROBOT.format(geom='<mesh filename="part.stl"/>'))
    assert main(["inspect", str(urdf)]) == 1
    err = capsys.readouterr().err
    assert f"{urdf}:4" in err and "not a regular file" in err and "Traceback" not in err


def test_hashing_never_reads_special_files(tmp_path):
    assert sha256_file("/dev/zero") == NOT_A_FILE
    assert sha256_file(tmp_path) == NOT_A_FILE
    if hasattr(os, "mkfifo"):
        os.mkfifo(tmp_path / "f")
        assert sha256_file(tmp_path / "f") == NOT_A_FILE  # no writer: a blocking open would hang
    (tmp_path / "x").write_bytes(b"abc")
    assert sha256_file(tmp_path / "x") == "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"


def test_generate_leaves_a_listed_device_alone(tmp_path, capsys):
    """A manifest entry that is (a link to) /dev/zero is never hashed, so never removed or hung on."""
    import json

    from setup_assist.emit.write import MANIFEST_NAME

    urdf = tmp_path / "robot.urdf"
    urdf.write_text(ROBOT.format(geom='<sphere radius="0.1"/>'))
    out = tmp_path / "pkg"
    assert main(["generate", str(urdf), "-o", str(out), "--samples", "200", "-q"]) == 0
    (out / "config" / "zero.yaml").symlink_to("/dev/zero")
    m = json.loads((out / MANIFEST_NAME).read_text())
    m["files"]["config/zero.yaml"] = "0" * 64
    (out / MANIFEST_NAME).write_text(json.dumps(m))
    assert main(["generate", str(urdf), "-o", str(out), "--samples", "200", "-q"]) == 0
    assert (out / "config" / "zero.yaml").is_symlink()


@needs_fifo
def test_xacro_include_of_a_fifo_or_device_is_refused(tmp_path, capsys):
    os.mkfifo(tmp_path / "part.xacro")
    for inc in ("part.xacro", "/dev/zero"):
        top = tmp_path / "top.urdf.xacro"
        top.write_text(
            '<?xml version="1.0"?>\n<robot name="r" xmlns:xacro="http://www.ros.org/wiki/xacro">\n'
            f'  <xacro:include filename="{inc}"/>\n  <link name="base"/>\n</robot>\n'
        )
        assert main(["inspect", str(top)]) == 1
        err = capsys.readouterr().err
        assert "not a regular file" in err and "Traceback" not in err


def test_optional_xacro_include_of_a_missing_file_still_works(tmp_path, capsys):
    top = tmp_path / "top.urdf.xacro"
    top.write_text(
        '<?xml version="1.0"?>\n<robot name="r" xmlns:xacro="http://www.ros.org/wiki/xacro">\n'
        '  <xacro:include filename="missing.xacro" optional="true"/>\n  <link name="base"/>\n</robot>\n'
    )
    assert main(["inspect", str(top)]) == 0
