"""Building and caching compiled modules: where the cache lives, what the key depends on,
and clear failures."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from robomodel.compiled import kernel_cache as build


def test_cache_dir_follows_the_environment(monkeypatch, tmp_path):
    monkeypatch.setenv(build.CACHE_ENV, str(tmp_path / "kernels"))
    assert build.cache_dir() == tmp_path / "kernels"
    monkeypatch.delenv(build.CACHE_ENV)
    default = build.cache_dir()
    assert default.name == "kernels" and "robomodel" in str(default)


def test_content_key_is_stable_and_sensitive():
    assert build.content_key("a", "b") == build.content_key("a", "b")
    assert build.content_key("a", "b") != build.content_key("ab")
    assert build.content_key("a", "b") != build.content_key("a", "c")


def test_editing_any_kernel_source_changes_the_source_digest(tmp_path):
    # A copy of the package: every file the kernels are built from is edited in turn, and
    # each edit must give another digest (so a stale cached kernel can never be reused).
    package = Path(build.__file__).resolve().parents[1]
    copy = tmp_path / "robomodel"
    for name in build.KERNEL_PACKAGES:
        shutil.copytree(package / name, copy / name, ignore=shutil.ignore_patterns("__pycache__"))
    original = build.source_digest(copy)
    assert original == build.source_digest(package)
    files = build.source_files(copy)
    assert {f.relative_to(copy).parts[0] for f in files} == set(build.KERNEL_PACKAGES)
    assert any(f.suffix == ".c" for f in files)  # the C templates count too
    for path in files:
        text = path.read_bytes()
        path.write_bytes(text + b"\n")
        assert build.source_digest(copy) != original, path.relative_to(copy)
        path.write_bytes(text)
    assert build.source_digest(copy) == original


def test_the_source_digest_is_part_of_every_key(monkeypatch):
    key = build.content_key("kernels", "x")
    monkeypatch.setattr(build, "_digest", "another source")
    assert build.content_key("kernels", "x") != key


def test_every_module_loaded_to_build_a_model_is_hashed(tmp_path):
    # Build a model in a fresh interpreter: every robomodel module it loaded must be among the
    # hashed sources. (Force modules are keyed by their own expression text and the same
    # source digest; the studies that parse the expressions cannot change the C.)
    script = (
        "import json, sys\n"
        "from robomodel.compiled.model import compile_model\n"
        "from robomodel.description.robot_file import load_robot\n"
        "model = compile_model(load_robot('pendulum2'), cache=False)\n"
        "print(json.dumps(sorted(m.__file__ for n, m in sys.modules.items()\n"
        "                        if n.startswith('robomodel') and getattr(m, '__file__', None))))\n"
    )
    env = {"ROBOMODEL_CACHE_DIR": str(tmp_path), "PATH": "/usr/bin:/bin"}
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, env=env, check=True
    )
    loaded = {Path(f).resolve() for f in json.loads(done.stdout)}
    hashed = set(build.source_files())
    package = Path(build.__file__).resolve().parents[1]
    unhashed = {f for f in loaded - hashed if f.parent != package}  # robomodel/__init__.py
    assert not unhashed, sorted(str(f.relative_to(package)) for f in unhashed)
    assert len(loaded & hashed) >= 10


def test_compiler_prefers_cc_and_skips_missing_ones(monkeypatch):
    monkeypatch.setenv("CC", "no-such-compiler-xyz")
    found = build.compiler()
    assert found is None or found[0] != "no-such-compiler-xyz"
    monkeypatch.setenv("CC", "gcc -O0")
    found = build.compiler()
    if found is not None and found[0] == "gcc":
        assert found == ["gcc", "-O0"]


MODULE = """
#define PY_SSIZE_T_CLEAN
#include <Python.h>
static struct PyModuleDef M = {PyModuleDef_HEAD_INIT, "NAME", NULL, -1, NULL};
PyMODINIT_FUNC PyInit_NAME(void) {
    PyObject *m = PyModule_Create(&M);
    PyModule_AddIntConstant(m, "answer", 42);
    return m;
}
"""


@pytest.mark.skipif(build.compiler() is None, reason="no C compiler")
def test_build_load_and_find_in_the_cache(tmp_path):
    name = "_robomodel_test_build"
    assert build.cached_module(name, tmp_path) is None
    mod = build.build_module(name, MODULE.replace("NAME", name), tmp_path, info={"x": 1})
    assert mod.answer == 42
    assert (tmp_path / f"{name}.c").exists() and (tmp_path / f"{name}.json").exists()
    assert build.cached_module(name, tmp_path).answer == 42
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


@pytest.mark.skipif(build.compiler() is None, reason="no C compiler")
def test_compiler_errors_are_reported(tmp_path):
    with pytest.raises(build.BuildError, match="C compiler failed on _robomodel_broken.c"):
        build.build_module("_robomodel_broken", "this is not C;", tmp_path)
    assert not [p for p in tmp_path.iterdir() if p.suffix == ".so"]


def test_no_compiler_is_a_build_error(monkeypatch, tmp_path):
    monkeypatch.setattr(build, "compiler", lambda: None)
    with pytest.raises(build.BuildError, match="no C compiler"):
        build.build_module("_robomodel_none", MODULE, tmp_path)
