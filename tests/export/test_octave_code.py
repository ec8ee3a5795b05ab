"""The Octave/MATLAB export: run by GNU Octave, it computes what robomodel's compiled model and
Pinocchio compute, returns the documented shapes, refuses wrong-size arguments in one line,
gives NaN where M is singular, and uses no syntax that MATLAB lacks.

Each check runs one Octave process on one script (Octave starts in well under a second);
results come back as text with 17 significant digits, which reads back as the same double.
"""

from __future__ import annotations

import dataclasses
import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from c_library import write_files
from export_cases import (
    ROBOTS,
    arguments,
    compare,
    compare_derivatives,
    exported,
    massless_turntable,
    states,
)

from robomodel.compiled.kernel_plan import plan_kernels
from robomodel.export.interface import DERIVATIVES, FUNCTIONS, ExportModel, export_model
from robomodel.export.octave_code import octave_expression, octave_files


@pytest.fixture(scope="module", autouse=True)
def octave() -> str:
    """``octave-cli``; skips without it, except under CI (``CI=true``), where it fails: the
    Octave export would go untested."""
    path = shutil.which("octave-cli")
    if path is None:
        message = "octave-cli is not on PATH (make setup installs GNU Octave)"
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(message)
        pytest.skip(message)
    return path


def run_octave(octave: str, folder: Path, script: str) -> str:
    """Run ``script`` in ``folder`` with Octave; its standard output. No history and no
    startup files, and ``HOME`` is the folder: nothing is read from or written to the
    user's home."""
    (folder / "check_export.m").write_text(script, encoding="utf-8")
    command = [octave, "--no-gui", "--norc", "--no-history", "--quiet", "check_export.m"]
    env = {**os.environ, "HOME": str(folder)}
    run = subprocess.run(command, cwd=folder, env=env, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stdout + run.stderr
    return run.stdout


def literal(x: np.ndarray, row: bool = False) -> str:
    """A vector as an Octave literal that reads back exactly (a column, or a row)."""
    return "[" + (", " if row else "; ").join(repr(float(v)) for v in x) + "]"


def octave_shape(name: str, n: int) -> tuple[int, ...]:
    """What each function returns in Octave (see the module's docstring)."""
    f = next(f for f in FUNCTIONS if f.name == name)
    if name == "link_frames":
        return (4, 4, n)
    if name == "potential_energy":
        return (1, 1)
    dims = tuple(n if d == "n" else int(d) for d in f.shape)
    return dims if len(dims) == 2 else (dims[0], 1)


def evaluate(octave: str, model: ExportModel, folder: Path, cases) -> list[dict[str, np.ndarray]]:
    """Every exported function at each state of ``cases``, in one Octave run: per state a
    dict of function name → its result, in the shapes robomodel's compiled model returns
    (the link frames moved to n x 4 x 4, the energy a 0-d array). The size Octave gave each
    result is checked against :func:`octave_shape`. Odd states pass row vectors."""
    write_files(octave_files(model), folder)
    lines = ["fid = fopen('results.txt', 'w');"]
    for k, state in enumerate(cases):
        for f in FUNCTIONS:
            args = ", ".join(literal(a, row=k % 2 == 1) for a in arguments(f.name, state))
            lines += [
                f"X = {model.name}_{f.name}({args});",
                f"fprintf(fid, '{f.name} {k} %d', ndims(X));",
                "fprintf(fid, ' %d', size(X));",
                "fprintf(fid, ' %.17g', X(:));",
                "fprintf(fid, '\\n');",
            ]
    lines.append("fclose(fid);")
    run_octave(octave, folder, "\n".join(lines) + "\n")
    results: list[dict[str, np.ndarray]] = [{} for _ in cases]
    for line in (folder / "results.txt").read_text().splitlines():
        name, k, ndims, *rest = line.split()
        dims = tuple(int(d) for d in rest[: int(ndims)])
        assert dims == octave_shape(name, model.n), f"{name}: Octave size {dims}"
        value = np.array([float(v) for v in rest[int(ndims) :]]).reshape(dims, order="F")
        if name == "link_frames":
            value = np.moveaxis(value, 2, 0)
        elif name == "potential_energy":
            value = value.reshape(())
        elif dims[1] == 1:
            value = value[:, 0]
        results[int(k)][name] = value
    assert all(len(r) == len(FUNCTIONS) for r in results), "a result is missing"
    return results


@pytest.mark.parametrize("key", ROBOTS)
def test_exported_octave_agrees_with_the_compiled_model_and_pinocchio(key, octave, tmp_path):
    results = evaluate(octave, exported(key), tmp_path, states(key))
    compare(key, results, "Octave")


@pytest.mark.parametrize(
    "key", [k if k.startswith("mp5") else pytest.param(k, marks=pytest.mark.slow) for k in ROBOTS]
)
def test_exported_octave_derivatives_agree_with_the_compiled_derivatives(key, octave, tmp_path):
    model = exported(key)
    write_files(octave_files(model), tmp_path)
    lines = ["fid = fopen('results.txt', 'w');"]
    for k, state in enumerate(states(key)):
        args = ", ".join(literal(a, row=k % 2 == 1) for a in state)
        for d in DERIVATIVES:
            outs = [f"X{m}" for m in range(len(d.outputs))]
            lines.append(f"[{', '.join(outs)}] = {model.name}_{d.name}({args});")
            for m, x in enumerate(outs):
                lines += [
                    f"fprintf(fid, '{d.name} {k} {m} %d %d', size({x}));",
                    f"fprintf(fid, ' %.17g', {x}(:));",
                    "fprintf(fid, '\\n');",
                ]
    lines.append("fclose(fid);")
    run_octave(octave, tmp_path, "\n".join(lines) + "\n")
    results: list[dict] = [{d.name: {} for d in DERIVATIVES} for _ in states(key)]
    for line in (tmp_path / "results.txt").read_text().splitlines():
        name, k, m, rows, cols, *values = line.split()
        assert (int(rows), int(cols)) == (model.n, model.n), f"{name}: size {rows} x {cols}"
        value = np.array([float(v) for v in values]).reshape((model.n, model.n), order="F")
        results[int(k)][name][int(m)] = value
    results = [{n: tuple(v[m] for m in sorted(v)) for n, v in r.items()} for r in results]
    compare_derivatives(key, results, "Octave")


def test_a_wrong_size_argument_is_a_one_line_error_and_the_help_states_shapes(octave, tmp_path):
    model = exported("mp5")
    write_files(octave_files(model), tmp_path)
    script = """\
calls = {@() mp5_mass_matrix(zeros(4, 1)), @() mp5_forward_dynamics(zeros(5, 1), zeros(1, 6), zeros(5, 1)), @() mp5_inverse_dynamics(zeros(5, 1), zeros(5, 1), zeros(5, 5))};
for k = 1:numel(calls)
  try
    calls{k}();
    disp('no error');
  catch err
    disp(['caught: ' err.message]);
  end
end
disp(help('mp5_link_frames'));
"""  # noqa: E501
    out = run_octave(octave, tmp_path, script)
    caught = [line for line in out.splitlines() if line.startswith("caught") or "no error" in line]
    assert caught == [
        "caught: mp5_mass_matrix: q must have 5 entries",
        "caught: mp5_forward_dynamics: qd must have 5 entries",
        "caught: mp5_inverse_dynamics: qdd must have 5 entries",
    ]
    assert "MP5_LINK_FRAMES the link frames A_01 ... A_0n in O_0" in out
    assert "A: 4 x 4 x 5." in out and "A(:, :, i) is A_0i" in out


@pytest.mark.parametrize("recursive", [True, False], ids=["articulated-body", "cholesky"])
def test_forward_dynamics_is_nan_where_the_mass_matrix_is_singular(recursive, octave, tmp_path):
    # A massless turntable carrying a point mass on joint 2's arm: at q2 = 0 the mass sits
    # on joint 1's axis, so M is singular there (and only there).
    robot = massless_turntable()
    model = export_model(robot)
    plan = plan_kernels(model.symbolic, recursive=recursive, tool_frame=True)
    assert (plan.forward is not None) == recursive  # both routes of forward dynamics
    model = dataclasses.replace(model, plan=plan)
    write_files(octave_files(model), tmp_path)
    script = """\
fmt = [repmat(' %.17g', 1, 2) '\\n'];
fprintf(fmt, massless_turntable_forward_dynamics([0; 0], [0; 0], [0; 0]));
q = [0; 0.4]; qd = [0.3; -0.2]; tau = [0; 1];
fprintf(fmt, massless_turntable_forward_dynamics(q, qd, tau));
fprintf(fmt, massless_turntable_mass_matrix(q));
fprintf(fmt, massless_turntable_bias(q, qd));
[A, B, Minv] = massless_turntable_forward_dynamics_derivatives([0; 0], [0; 0], [0; 0]);
fprintf(fmt, [A, B, Minv]);
[A, B, Minv] = massless_turntable_forward_dynamics_derivatives(q, qd, tau);
fprintf(fmt, Minv * massless_turntable_mass_matrix(q));
"""
    out = run_octave(octave, tmp_path, script)
    rows = np.array([[float(v) for v in line.split()] for line in out.splitlines()])
    assert rows.shape == (13, 2)
    assert np.all(np.isnan(rows[5:11]))  # every derivative NaN where M is singular
    np.testing.assert_allclose(rows[11:13], np.eye(2), atol=1e-12)
    assert np.all(np.isnan(rows[0]))
    qdd, mass, h = rows[1], rows[2:4], rows[4]
    assert np.all(np.isfinite(qdd))
    # M qdd = tau - h: the solve is right, to rounding.
    np.testing.assert_allclose(mass @ qdd, np.array([0.0, 1.0]) - h, rtol=0, atol=1e-12)


SYNTAX = {
    "a # comment": re.compile(r"#"),
    "endfunction/endif/endfor/endwhile": re.compile(r"\bend(function|if|for|while)\b"),
    "!= or !": re.compile(r"!"),
    "++, --, +=, -=, *=, /=": re.compile(r"\+\+|--(?!-)|[-+*/]="),
    "** (power)": re.compile(r"\*\*"),
    "a double-quoted string": re.compile(r'"'),
    "printf or puts": re.compile(r"\b(printf|puts)\("),
}


@pytest.mark.parametrize("key", ["mp5", "panda"])
def test_the_files_use_only_syntax_matlab_shares(key):
    files = octave_files(exported(key))
    names = [f"{key}_{f.name}.m" for f in (*FUNCTIONS, *DERIVATIVES)]
    assert sorted(files) == sorted([f"{key}_example.m", *names])
    for name, text in files.items():
        assert text.isascii(), name
        for what, pattern in SYNTAX.items():
            match = pattern.search(text)
            assert match is None, f"{name}: {what} at {text[match.start() - 40 : match.end()]!r}"
        lines = text.splitlines()
        if name == f"{key}_example.m":  # a script: an H1 line, no functions
            assert lines[0].startswith(f"% {key.upper()}_EXAMPLE ")
            assert not any(line.startswith("function ") for line in lines)
            continue
        outputs = r"(\w+|\[\w+(, \w+)*\])"
        assert re.fullmatch(rf"function {outputs} = {name[:-2]}\(\w+(, \w+)*\)", lines[0]), name
        assert lines[1].startswith(f"%{name[:-2].upper()} "), f"{name}: no H1 line"
        # MATLAB: where one function of a file ends with `end`, every one must.
        functions = sum(line.startswith("function ") for line in lines)
        assert functions == sum(line == "end" for line in lines), name


def test_constants_read_back_in_octave_as_the_same_doubles(octave, tmp_path):
    """Floats keep every digit (sympy's printer writes 15 for a double), big integers and
    rationals are the correctly rounded doubles; a constant beyond double range is refused."""
    values = [
        sp.Float(1 / 3 + 1e-16),
        sp.Float(0.1 + 0.2),
        sp.Float(5e-324),
        sp.Float(1.7976931348623157e308),
        sp.Float(-123456789.12345678),
        sp.Integer(2**60 + 1),
        sp.Rational(1, 3),
        sp.Rational(-22, 7),
    ]
    x = sp.Symbol("x")
    texts = [octave_expression(v * x, {x: "x"}) for v in values]
    script = "x = 1;\n" + "".join(f"fprintf('%.17g\\n', {t});\n" for t in texts)
    out = run_octave(octave, tmp_path, script)
    got = [float(v) for v in out.split()]
    assert got == [float(v) for v in values], list(zip(texts, got, strict=True))
    with pytest.raises(ValueError, match="beyond double precision"):
        octave_expression(sp.Float("1e400") * x, {x: "x"})


def test_the_example_script_runs_and_checks_the_model(octave, tmp_path):
    model = exported("mp5")
    folder = write_files(octave_files(model), tmp_path)
    out = run_octave(octave, folder, "mp5_example\n")
    assert "forward(inverse(qdd)) - qdd" in out and "tool at" in out, out
