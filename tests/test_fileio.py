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


def test_output_lock_is_reentrant_and_released_even_with_a_forked_child_alive(tmp_path):
    import fcntl
    import signal

    from setup_assist.fileio import output_lock

    d = tmp_path / "pkg"
    with output_lock(d):
        with output_lock(d):  # generate holds it around write_config, which takes it again
            pass
        pid = os.fork()
        if pid == 0:  # a pool worker forked while the lock is held: it inherits the descriptor
            signal.pause()
            os._exit(0)
    try:
        fd = os.open(d, os.O_RDONLY | os.O_DIRECTORY)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)  # free although the child still runs
        finally:
            os.close(fd)
    finally:
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)


def test_write_bytes_atomic_refuses_special_files_and_keeps_them(tmp_path):
    from setup_assist.errors import OutputError
    from setup_assist.fileio import write_bytes_atomic

    fifo = tmp_path / "f"
    os.mkfifo(fifo)
    with pytest.raises(OutputError, match="a FIFO is in the way") as e:
        write_bytes_atomic(fifo, b"x")
    assert e.value.exit_code == 2 and stat.S_ISFIFO(os.lstat(fifo).st_mode)
    with pytest.raises(OutputError, match="a FIFO") as e:
        write_bytes_atomic(fifo, b"x", within=tmp_path)
    assert e.value.exit_code == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f"]  # no temp file left


def test_write_output_streams(capsys, tmp_path):
    from setup_assist.fileio import write_output, writes_stdout

    write_output("-", "a\n")
    write_output("/dev/stdout", "b\n")
    write_output("/dev/stderr", "c\n")
    out = capsys.readouterr()
    assert out.out == "a\nb\n" and out.err == "c\n"
    assert writes_stdout("-") and writes_stdout("/dev/stdout") and not writes_stdout(tmp_path / "x")


def test_signals_are_deferred_while_a_package_is_written(tmp_path):
    import signal

    from setup_assist.emit.write import write_config

    got = []
    old = signal.signal(signal.SIGUSR1, lambda *a: None)
    prev = signal.signal(signal.SIGTERM, lambda s, f: got.append(len(list((tmp_path / "pkg").rglob("*")))))
    try:
        import setup_assist.emit.write as w

        real = w._write_locked

        def slow(*a, **k):
            os.kill(os.getpid(), signal.SIGTERM)  # arrives in the middle of the write
            assert got == []  # ... and is held back
            return real(*a, **k)

        w._write_locked = slow
        try:
            write_config(tmp_path / "pkg", {"a.txt": "a", "b/c.txt": "c"}, {})
        finally:
            w._write_locked = real
        assert got == [4]  # delivered after both files, their directory and the manifest were written
    finally:
        signal.signal(signal.SIGTERM, prev)
        signal.signal(signal.SIGUSR1, old)


def test_write_output_lets_a_broken_pipe_through(monkeypatch):
    """`--json - | head`: the CLI ends quietly (exit 0) on BrokenPipeError, so it is not wrapped."""
    import sys

    from setup_assist.fileio import write_output

    def broken(_):
        raise BrokenPipeError(32, "Broken pipe")

    monkeypatch.setattr(sys.stdout, "write", broken)
    with pytest.raises(BrokenPipeError):
        write_output("-", "x")


def test_iter_json_gives_the_bytes_of_dumps_json(tmp_path):
    """Streaming a report changes no byte: same text as dumps_json, to a file and to a FIFO."""
    import threading

    import numpy as np

    from setup_assist.fileio import dumps_json, iter_json, write_output

    rng = np.random.default_rng(0)
    obj = {
        "pairs": [
            {"w": {f"j{k}": float(v) for k, v in enumerate(rng.random(50))}, "n": np.int64(i)} for i in range(300)
        ],
        "z": ["é", "\u2028", None, True, 1e-300, np.float64(2.5)],
        "a": np.arange(4),
    }
    want = dumps_json(obj)
    assert "".join(iter_json(obj)) == want
    write_output(tmp_path / "o.json", iter_json(obj))
    assert (tmp_path / "o.json").read_text(encoding="utf-8") == want
    fifo = tmp_path / "f"
    os.mkfifo(fifo)
    got = []
    t = threading.Thread(target=lambda: got.append(fifo.read_bytes()))
    t.start()
    write_output(fifo, iter_json(obj))
    t.join(30)
    assert got == [want.encode("utf-8")] and fifo.is_fifo()
