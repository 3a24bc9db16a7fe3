"""Atomic writes: content, permissions, no temp files left behind."""

from __future__ import annotations

import os
import stat

import pytest

from setup_assist.fileio import dumps_json, write_json_atomic, write_text_atomic


def test_atomic_write_mode_and_cleanup(tmp_path):
    p = tmp_path / "sub" / "a.txt"
    write_text_atomic(p, "hello\n")
    assert p.read_text() == "hello\n"
    mode = stat.S_IMODE(os.stat(p).st_mode)
    mask = os.umask(0)
    os.umask(mask)
    assert mode == 0o666 & ~mask  # not mkstemp's 0600
    os.chmod(p, 0o640)
    write_text_atomic(p, "again\n")
    assert stat.S_IMODE(os.stat(p).st_mode) == 0o640 and p.read_text() == "again\n"
    assert sorted(x.name for x in p.parent.iterdir()) == ["a.txt"]


def test_failed_write_leaves_old_file(tmp_path):
    p = tmp_path / "a.json"
    write_json_atomic(p, {"b": 1, "a": 2})
    assert p.read_text() == '{\n  "a": 2,\n  "b": 1\n}\n'
    with pytest.raises(ValueError):
        write_json_atomic(p, {"x": float("nan")})
    assert p.read_text() == dumps_json({"a": 2, "b": 1})
    assert [x.name for x in tmp_path.iterdir()] == ["a.json"]
