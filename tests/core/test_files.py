"""Atomic writes: the permissions a plain open() gives, no half-written or leftover files."""

from __future__ import annotations

import os
import secrets
import stat

import pytest

from robomodel.core import files
from robomodel.core.files import atomic_write_bytes, atomic_write_text

posix_only = pytest.mark.skipif(os.name != "posix", reason="permission bits are POSIX")


@pytest.fixture
def umask():
    """Set the process's umask for one test (returned as a setter), restored afterwards."""
    previous = os.umask(0o022)
    try:
        yield os.umask
    finally:
        os.umask(previous)


def mode(path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


@posix_only
@pytest.mark.parametrize("mask, expected", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_a_new_file_gets_the_permissions_of_a_plain_open(umask, tmp_path, mask, expected):
    umask(mask)
    written = atomic_write_bytes(tmp_path / "result.json", b"{}")
    with open(tmp_path / "plain.json", "wb") as fh:
        fh.write(b"{}")
    assert mode(written) == expected == mode(tmp_path / "plain.json")


@posix_only
def test_a_replaced_file_follows_the_umask_too(umask, tmp_path):
    # A file that the old code wrote private (0o600, through mkstemp) is readable again
    # by the group and others once it is written anew.
    target = tmp_path / "table.csv"
    target.write_bytes(b"old")
    target.chmod(0o600)
    umask(0o022)
    atomic_write_text(target, "new")
    assert target.read_text() == "new" and mode(target) == 0o644


def test_text_is_utf8_and_nothing_is_left_beside_it(tmp_path):
    atomic_write_text(tmp_path / "units.txt", "kg·m² µs")
    assert (tmp_path / "units.txt").read_bytes() == "kg·m² µs".encode()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["units.txt"]


def test_a_failed_write_keeps_the_old_file_and_leaves_no_temporary(monkeypatch, tmp_path):
    target = tmp_path / "report.html"
    target.write_text("old report")

    def interrupted(src, dst):
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "replace", interrupted)
    with pytest.raises(KeyboardInterrupt):
        atomic_write_text(target, "new report")
    monkeypatch.undo()
    assert target.read_text() == "old report"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.html"]


def test_a_temporary_name_that_is_taken_is_never_opened(monkeypatch, tmp_path):
    # Another process's (or an attacker's) file under the first random name stays as it was.
    names = iter(["aaaaaaaa", "bbbbbbbb"])
    monkeypatch.setattr(secrets, "token_hex", lambda n: next(names))
    taken = tmp_path / ".out.txt.aaaaaaaa.tmp"
    taken.write_text("someone else's")
    atomic_write_text(tmp_path / "out.txt", "mine")
    assert (tmp_path / "out.txt").read_text() == "mine"
    assert taken.read_text() == "someone else's"
    assert sorted(p.name for p in tmp_path.iterdir()) == [taken.name, "out.txt"]


def test_a_missing_folder_is_an_error_naming_it(tmp_path):
    with pytest.raises(FileNotFoundError, match="missing"):
        atomic_write_bytes(tmp_path / "missing" / "x.bin", b"1")
    assert files.__all__ == ["atomic_write_bytes", "atomic_write_text"]


def test_a_full_disk_names_the_target_and_leaves_nothing(monkeypatch, tmp_path):
    import errno

    target = tmp_path / "trajectory.csv"
    real_fdopen = os.fdopen

    class Full:
        def __init__(self, fd, mode):
            self.fh = real_fdopen(fd, mode)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.fh.close()

        def write(self, data):
            raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "fdopen", Full)
    with pytest.raises(OSError) as caught:
        atomic_write_text(target, "t,q1\n0,0\n")
    assert caught.value.errno == errno.ENOSPC and caught.value.filename == str(target)
    assert list(tmp_path.iterdir()) == []


def test_a_folder_that_cannot_hold_files_is_named_as_asked(tmp_path):
    # /proc/self/x is a path no temporary can be made beside: the error names x, not the
    # temporary's name (issue 25: the CLI then says one line about the user's own path)
    target = tmp_path / "not-a-folder" / "x"
    (tmp_path / "not-a-folder").write_text("a file")
    with pytest.raises(OSError) as caught:
        atomic_write_text(target, "1")
    assert caught.value.filename == str(target)
    assert "cannot write here" in str(caught.value)
