"""Extreme numbers in every numeric option of every verb (issue 25.5): whatever the value —
1e308, 1e-320, NaN, ±inf, -0, just past the magnitude rule (1e61), a 23-digit integer — a
command answers with exit status 0 (or 1: stopped early, unreachable) and finite numbers,
or 2 and one line; never a bug (3), a traceback or numpy's ``RuntimeWarning``.

The cheap verbs (dynamics, fk, regressor, simulate, derive) are drawn by hypothesis; the
ones that plan, optimise or expand (reach, excite, analytic) take the harshest values each.
mp5 and pendulum2 compile once (the kernel cache) and every run is in this process.
"""

from __future__ import annotations

import re

import pytest
from cli_runner import run_cli
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

EXTREMES = [
    "1e308", "-1e308", "1e-320", "nan", "inf", "-inf", "-0", "0", "1e60", "-1e60", "1e61",
    "-1e61", "1e-61", "1e-60", "99999999999999999999999", "-1", "1e9",
]  # fmt: skip

NON_FINITE = re.compile(r"(?<![\w.])(nan|-?inf|NaN|-?Infinity)(?![\w])")


def vector(value: str, n: int) -> str:
    """``value`` first, the other entries ordinary."""
    return ",".join([value] + ["0.1"] * (n - 1))


# (verb and the arguments it needs, the option, how the value is written: a number or a
# vector of n), one row per numeric option of the cheap verbs
CHEAP = [
    (["dynamics", "mp5"], "--q", 5),
    (["dynamics", "mp5", "--q", "0.1,0.2,0.3,0.4,0.5"], "--qd", 5),
    (["dynamics", "mp5", "--q", "0.1,0.2,0.3,0.4,0.5", "--qd", "1,1,1,1,1"], "--qdd", 5),
    (["dynamics", "mp5", "--q", "0.1,0.2,0.3,0.4,0.5", "--qd", "1e60,0,0,0,1e60"], "--tau", 5),
    (["dynamics", "pendulum2", "--q", "0.1,0.2", "--qd", "1e60,1e60", "--tau", "1,1"],
     "--qd", 2),
    (["fk", "mp5"], "--q", 5),
    (["fk", "pendulum2", "--json"], "--q", 2),
    (["regressor", "mp5"], "--q", 5),
    (["regressor", "mp5", "--q", "0,0,0,0,0"], "--qd", 5),
    (["regressor", "mp5", "--q", "0,0,0,0,0"], "--qdd", 5),
    (["derive", "pendulum2"], "--forces", 2),
    (["simulate", "pendulum2", "--forces", "0,0"], "--t-end", 0),
    (["simulate", "pendulum2", "--forces", "0,0", "--t-end", "0.05"], "--t0", 0),
    (["simulate", "pendulum2", "--forces", "0,0", "--t-end", "0.05"], "--dt", 0),
    (["simulate", "pendulum2", "--forces", "0,0", "--t-end", "0.05", "--dt", "0.01"],
     "--every", 0),
    (["simulate", "pendulum2", "--forces", "0,0", "--t-end", "0.05"], "--rtol", 0),
    (["simulate", "pendulum2", "--forces", "0,0", "--t-end", "0.05"], "--atol", 0),
    (["simulate", "pendulum2", "--forces", "0,0", "--t-end", "0.05"], "--samples", 0),
    (["simulate", "pendulum2", "--forces", "0,0", "--t-end", "0.05"], "--q0", 2),
    (["simulate", "pendulum2", "--forces", "0,0", "--t-end", "0.05"], "--qd0", 2),
    (["simulate", "pendulum2", "--t-end", "0.05"], "--forces", 2),
]  # fmt: skip

# the verbs that plan, optimise or expand: every option with the harshest values
HEAVY = [
    (["reach", "mp5", "--no-plots"], "--to", 3),
    (["reach", "mp5", "--no-plots", "--to", "0.3,0.2,0.5"], "--from", 5),
    (["reach", "mp5", "--no-plots", "--to", "0.3,0.2,0.5"], "--duration", 0),
    (["reach", "mp5", "--no-plots", "--to", "0.3,0.2,0.5", "--control", "computed-torque"],
     "--omega", 0),
    (["reach", "mp5", "--no-plots", "--to", "0.3,0.2,0.5"], "--mismatch", 0),
    (["excite", "pendulum2", "--no-plots", "--starts", "1", "--max-iterations", "2"],
     "--duration", 0),
    *(
        (["excite", "pendulum2", "--no-plots", "--duration", "2", "--starts", "1",
          "--max-iterations", "2"], option, n)
        for option, n in [
            ("--harmonics", 0), ("--periods", 0), ("--samples", 0), ("--rate", 0),
            ("--velocity", 2), ("--acceleration", 2), ("--q-start", 2), ("--seed", 0),
            ("--starts", 0), ("--max-iterations", 0), ("--tolerance", 0), ("--window", 0),
        ]
    ),
    *(
        (["analytic", "pendulum2", "--no-plots", "--order", "2", "--t-end", "0.5"], option, n)
        for option, n in [
            ("--forces", 2), ("--q0", 2), ("--qd0", 2), ("--about", 2), ("--t-end", 0),
            ("--order", 0),
        ]
    ),
    (["analytic", "pendulum2", "--no-plots", "--order", "2", "--t-end", "0.5", "--controller",
      "pd"], "--kp", 0),
]  # fmt: skip

HARSHEST = ["1e308", "nan", "-inf", "1e61", "1e-320", "99999999999999999999999"]

SETTINGS = ["m2=1e308", "m2=nan", "l1=1e61", "l1=1e-320", "l2=-1e61", "m1=1e-61"]


def check(args: list[str]) -> None:
    """The command's answer is one of the three allowed, with nothing leaked."""
    code, out, err = run_cli(*args)
    assert code in (0, 1, 2), f"{args}: exit {code}\n{err}"
    for leak in ("Traceback", "RuntimeWarning", "encountered in", "robomodel: bug"):
        assert leak not in err, f"{args}: {leak}\n{err}"
    if code == 2:  # one line per mistake (a robot file may hold several), at the end
        lines = err.splitlines()
        first = next((i for i, x in enumerate(lines) if x.startswith("robomodel: error: ")), None)
        assert first is not None, f"{args}\n{err}"
        assert all(x.startswith("robomodel: error: ") for x in lines[first:]), f"{args}\n{err}"
    if code == 0:
        assert NON_FINITE.search(out) is None, f"{args}: a non-finite number printed\n{out}"


def arguments(case: tuple, value: str, tmp_path=None) -> list[str]:
    base, option, n = case
    written = vector(value, n) if n else value
    args = [*base, f"{option}={written}"]
    if base[0] in ("reach", "excite", "analytic"):
        args += ["--out", str(tmp_path / f"out-{abs(hash((option, value)))}")]
    return args


@given(st.sampled_from(CHEAP), st.sampled_from(EXTREMES))
@example(CHEAP[11], "1e308")  # an inf step budget: OverflowError, exit 3
@example(CHEAP[11], "1e60")  # 10^64 steps: the C integrator's TypeError, exit 3
@example(CHEAP[12], "-1e308")  # the span t_end - t0 overflows
@settings(max_examples=120, deadline=None, suppress_health_check=list(HealthCheck))
def test_cheap_verbs_answer_any_number_in_any_option(case, value):
    check(arguments(case, value))


@pytest.mark.parametrize("setting", SETTINGS)
def test_set_values_beyond_the_rule_are_refused_in_a_line_each(setting):
    check(["dynamics", "pendulum2", "--q", "0.1,0.2", "--set", setting])
    check(["fk", "pendulum2", "--q", "0.1,0.2", "--set", setting])


@pytest.mark.slow
@pytest.mark.parametrize("case", HEAVY, ids=[f"{c[0][0]} {c[1]}" for c in HEAVY])
def test_planning_and_searching_verbs_answer_the_harshest_numbers(tmp_path, case):
    for value in HARSHEST:
        check(arguments(case, value, tmp_path))
