"""Building and caching compiled modules: where the cache lives, what the key depends on,
and clear failures."""

from __future__ import annotations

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
