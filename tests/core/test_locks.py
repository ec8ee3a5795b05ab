"""One writer per results folder: a second process is refused naming the first; a killed
holder leaves no lock that outlives it."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

from robomodel.core.locks import FolderBusyError, folder_lock, lock_path

pytestmark = pytest.mark.skipif(os.name != "posix", reason="flock is POSIX")

HOLD = """
import sys, time
from robomodel.core.locks import folder_lock
with folder_lock(sys.argv[1]):
    print("held", flush=True)
    time.sleep(60)
"""


def _holder(target):
    proc = subprocess.Popen(
        [sys.executable, "-c", HOLD, str(target)], stdout=subprocess.PIPE, text=True
    )
    assert proc.stdout.readline().strip() == "held"
    return proc


def test_a_second_process_is_refused_naming_the_first(tmp_path):
    target = tmp_path / "sweep"
    proc = _holder(target)
    try:
        busy = rf"process {proc.pid}\) is writing into it"
        with pytest.raises(FolderBusyError, match=busy), folder_lock(target):
            pass
    finally:
        proc.kill()
        proc.wait()


def test_a_killed_holder_leaves_the_folder_free(tmp_path):
    target = tmp_path / "sweep"
    proc = _holder(target)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert lock_path(target).exists()  # the file stays; the lock went with the process
    deadline = time.monotonic() + 5
    while True:
        try:
            with folder_lock(target):
                assert lock_path(target).read_text().strip() == str(os.getpid())
            break
        except FolderBusyError:  # pragma: no cover - the kernel frees it at exit
            assert time.monotonic() < deadline
            time.sleep(0.05)


def test_the_lock_is_released_after_the_block_and_after_an_error(tmp_path):
    target = tmp_path / "run"
    with pytest.raises(RuntimeError), folder_lock(target):
        raise RuntimeError("a failed run")
    with folder_lock(target):
        pass
