"""A run stopped by SIGTERM keeps what it did, marked incomplete, as Ctrl-C does (issue 13)."""

from __future__ import annotations

import json
import signal
import subprocess
import time

import pytest
from cli_runner import cli_command

pytestmark = pytest.mark.slow  # a real process, stopped by a real signal


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_keeps_the_history_and_marks_the_folder(tmp_path, mp5_compiled, sig, code):
    out = tmp_path / "long"
    (out).mkdir()
    (out / ".robomodel").write_text("an earlier run\n")
    (out / "report.html").write_text("an earlier run's page")
    # 10^7 fixed steps: about 15 s, well within the step budget
    command = cli_command(
        "simulate", "mp5", "--forces", "6000*sin(t),1000,700,900,0.01", "--t-end", "100",
        "--dt", "1e-5", "--no-limits", "--no-progress", "--every", "100", "--out", out,
    )  # fmt: skip
    # The kernels are in the test cache already (mp5_compiled); how long the process takes to
    # start (imports, the robot, the kernels) is measured under this machine's load with a
    # short run first, so that the signal lands while the long run steps, on a busy machine too.
    short = [*command[: command.index("--t-end") + 1], "0.01", *command[command.index("--dt") :]]
    short[-1] = str(tmp_path / "short")
    start = time.perf_counter()
    subprocess.run(short, capture_output=True, timeout=120, check=True)
    startup = time.perf_counter() - start
    process = subprocess.Popen(command, stderr=subprocess.PIPE, text=True)
    time.sleep(startup + 1.0)
    process.send_signal(sig)
    _, err = process.communicate(timeout=60)
    assert process.returncode == code, err
    assert "what was done is kept" in err and "Traceback" not in err
    assert "incomplete" in (out / "INCOMPLETE.txt").read_text()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and 0 < summary["final"]["t"] < 100
    rows = (out / "trajectory.csv").read_text().splitlines()
    assert len(rows) > 2
    assert not (out / "report.html").exists()  # no mix with the earlier run
    assert not (out / "figures").exists()  # nothing drawn after the stop
