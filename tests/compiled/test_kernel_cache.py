"""Building and caching compiled modules: where the cache lives, what the key depends on,
clear failures, and a cache that heals itself (damaged entries, unusable folders, leftovers
of interrupted builds, concurrent builds, file permissions)."""

from __future__ import annotations

import hashlib
import importlib.machinery
import json
import os
import re
import shutil
import stat
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

from robomodel.compiled import kernel_cache as build


def test_cache_dir_follows_the_environment(monkeypatch, tmp_path):
    monkeypatch.setenv(build.CACHE_ENV, str(tmp_path / "kernels"))
    assert build.cache_dir() == tmp_path / "kernels"
    assert (tmp_path / "kernels").is_dir()  # created on first use
    monkeypatch.delenv(build.CACHE_ENV)
    default = build.default_cache_dir()  # not cache_dir(): nothing is created in the home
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

SUFFIX = importlib.machinery.EXTENSION_SUFFIXES[0]  # what the cache names a .so
needs_cc = pytest.mark.skipif(build.compiler() is None, reason="no C compiler")


@needs_cc
def test_build_load_and_find_in_the_cache(tmp_path):
    name = "_robomodel_test_build"
    assert build.cached_module(name, tmp_path) is None
    mod = build.build_module(name, MODULE.replace("NAME", name), tmp_path, info={"x": 1})
    assert mod.answer == 42
    assert (tmp_path / f"{name}.c").exists() and (tmp_path / f"{name}.json").exists()
    assert build.cached_module(name, tmp_path).answer == 42
    # Nothing is left but the entry and the folder's (empty) lock file: no temporaries.
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        ["cache.lock", f"{name}.c", f"{name}.json", f"{name}{SUFFIX}"]
    )
    so = tmp_path / f"{name}{SUFFIX}"
    recorded = json.loads((tmp_path / f"{name}.json").read_text())["sha256"]
    assert recorded == {
        so.name: hashlib.sha256(so.read_bytes()).hexdigest(),
        f"{name}.c": hashlib.sha256((tmp_path / f"{name}.c").read_bytes()).hexdigest(),
    }


@pytest.mark.skipif(build.compiler() is None, reason="no C compiler")
def test_compiler_errors_are_reported(tmp_path):
    with pytest.raises(
        build.BuildError, match=r"C compiler \S+ failed on _robomodel_broken.c: error"
    ):
        build.build_module("_robomodel_broken", "this is not C;", tmp_path)
    assert not [p for p in tmp_path.iterdir() if p.suffix == ".so"]


def test_no_compiler_is_a_build_error(monkeypatch, tmp_path):
    monkeypatch.setattr(build, "compiler", lambda: None)
    with pytest.raises(build.BuildError, match="no C compiler"):
        build.build_module("_robomodel_none", MODULE, tmp_path)


# --- A cache that heals itself ---------------------------------------------------------


def small_entry(folder: Path, name: str = "_robomodel_test_heal") -> Path:
    """Build the small test module into ``folder``; its .so."""
    build.build_module(name, MODULE.replace("NAME", name), folder, info={"robot": "test"})
    return folder / f"{name}{SUFFIX}"


def rewrite(path: Path, data: bytes) -> None:
    # A new file under the old name, never the old one changed in place: this process has
    # the old one mapped (it loaded it), and the loader hands back the same mapping for the
    # same path, so an in-place edit would corrupt the module this process already runs.
    path.with_name(path.name + ".new").write_bytes(data)
    os.replace(path.with_name(path.name + ".new"), path)


def flip_a_byte(path: Path) -> None:
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0x40
    rewrite(path, bytes(data))


def truncate(path: Path) -> None:
    rewrite(path, path.read_bytes()[: path.stat().st_size // 3])


def meta_of(path: Path) -> Path:
    return path.with_name(path.name.split(".")[0] + ".json")


def delete_json(path: Path) -> None:
    meta_of(path).unlink()


def garble_json(path: Path) -> None:
    meta_of(path).write_bytes(b'{"module": "_robo\x00\xff')


def forget_hash(path: Path) -> None:
    meta = json.loads(meta_of(path).read_text())
    meta_of(path).write_text(json.dumps({k: v for k, v in meta.items() if k != "sha256"}))


@needs_cc
@pytest.mark.parametrize(
    "damage, reason",
    [
        (flip_a_byte, "SHA-256 is not the one recorded"),
        (truncate, "SHA-256 is not the one recorded"),
        (delete_json, r"metadata \(.json\) is missing"),
        (garble_json, r"metadata \(.json\) cannot be read"),
        (forget_hash, "records no SHA-256"),
    ],
)
def test_a_damaged_entry_is_never_loaded_but_removed_and_built_again(
    monkeypatch, tmp_path, damage, reason
):
    name = f"_robomodel_test_{damage.__name__}"  # one name per case: each is loaded once
    so = small_entry(tmp_path, name)
    damage(so)
    loads = []
    real_load = build._load
    monkeypatch.setattr(build, "_load", lambda m, p: loads.append(p) or real_load(m, p))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert build.cached_module(name, tmp_path) is None
    assert loads == []  # the damaged file never reached the dynamic loader
    assert len(caught) == 1 and caught[0].category is RuntimeWarning
    message = str(caught[0].message)
    assert "\n" not in message and name in message and str(tmp_path) in message
    assert re.search(reason, message), message
    assert not list(tmp_path.glob(f"{name}.*"))  # the whole entry is gone
    # Built again, it loads (and is checked) without a word.
    small_entry(tmp_path, name)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert build.cached_module(name, tmp_path).answer == 42
    assert loads == [so, so]  # the fresh build, then the checked cached one


@needs_cc
def test_an_entry_with_only_its_json_is_built_again_silently(tmp_path):
    so = small_entry(tmp_path, "_robomodel_test_json_only")
    so.unlink()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert build.cached_module(so.name.split(".")[0], tmp_path) is None


RUN_MODEL = """
import json, warnings
import numpy as np
from robomodel.compiled.model import compile_model
from robomodel.description.robot_file import load_robot
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    model = compile_model(load_robot("pendulum2"), backend="c")
q, qd = np.array([0.3, -1.1]), np.array([0.7, 0.2])
print(json.dumps({
    "module": model.info.module, "from_cache": model.info.from_cache,
    "M": model.mass_matrix(q).tolist(), "h": model.bias(q, qd).tolist(),
    "warnings": [str(w.message) for w in caught],
}))
"""


@needs_cc
def test_compile_model_heals_a_flipped_byte_in_its_cache(tmp_path):
    # Each run is its own process, so a crash in the loader (what a flipped bit in a .so
    # used to give, 7 times in 10) would show as a signal, not take the tests down.
    env = {**os.environ, build.CACHE_ENV: str(tmp_path)}

    def run() -> dict:
        done = subprocess.run(
            [sys.executable, "-c", RUN_MODEL], capture_output=True, text=True, env=env, timeout=300
        )
        assert done.returncode == 0, (done.returncode, done.stderr[-2000:])
        return json.loads(done.stdout)

    first = run()
    assert not first["from_cache"] and first["warnings"] == []
    so = tmp_path / f"{first['module']}{SUFFIX}"
    flip_a_byte(so)
    healed = run()
    assert not healed["from_cache"]  # rebuilt, not loaded
    assert len(healed["warnings"]) == 1 and first["module"] in healed["warnings"][0]
    for key in ("M", "h"):  # the same build: the same numbers (kg·m², N·m)
        np.testing.assert_allclose(healed[key], first[key], rtol=1e-12, atol=1e-12)
    again = run()
    assert again["from_cache"] and again["warnings"] == []


@pytest.fixture
def fresh_decisions(monkeypatch, tmp_path):
    """No remembered cache folder, and a temporary directory of this test."""
    monkeypatch.setattr(build, "_decided", {})
    temp = tmp_path / "tmp"
    temp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(temp))
    return temp


def a_file_in_its_place(folder: Path) -> Path:
    folder.write_text("not a folder")
    return folder


def a_file_above_it(folder: Path) -> Path:
    folder.write_text("not a folder")
    return folder / "kernels"


@pytest.mark.parametrize(
    "make, reason",
    [(a_file_in_its_place, "a file is in its place"), (a_file_above_it, "not a directory")],
)
def test_an_unusable_cache_folder_falls_back_to_a_temporary_one(
    monkeypatch, tmp_path, fresh_decisions, make, reason
):
    wanted = make(tmp_path / "cache")
    monkeypatch.setenv(build.CACHE_ENV, str(wanted))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        folder = build.cache_dir()
        assert build.cache_dir() == folder  # decided once: one warning per process
        assert build.cache_entries() == [] and build.clear_cache() == 0
    assert [w.category for w in caught] == [RuntimeWarning]
    message = str(caught[0].message)
    assert "\n" not in message and str(wanted) in message and reason in message
    assert str(folder) in message and folder.parent == fresh_decisions and folder.is_dir()
    if hasattr(os, "getuid"):
        assert folder.name == f"robomodel-kernels-{os.getuid()}"
        assert stat.S_IMODE(folder.stat().st_mode) == 0o700


def test_a_cache_folder_that_is_not_writable_falls_back(monkeypatch, tmp_path, fresh_decisions):
    # Read-only and permission-denied folders both fail the access check (as root nothing
    # is denied, so the check is what is replaced here).
    wanted = tmp_path / "readonly"
    wanted.mkdir()
    monkeypatch.setenv(build.CACHE_ENV, str(wanted))
    real_access = os.access
    monkeypatch.setattr(os, "access", lambda p, m: Path(p) != wanted and real_access(p, m))
    with pytest.warns(RuntimeWarning, match="it is not writable"):
        folder = build.cache_dir()
    assert folder != wanted and folder.parent == fresh_decisions


@needs_cc
def test_builds_work_in_the_temporary_cache(monkeypatch, tmp_path, fresh_decisions):
    monkeypatch.setenv(build.CACHE_ENV, str(a_file_in_its_place(tmp_path / "cache")))
    with pytest.warns(RuntimeWarning, match="cannot use the kernel cache folder"):
        folder = build.cache_dir()
    name = "_robomodel_test_fallback"
    assert build.build_module(name, MODULE.replace("NAME", name)).answer == 42
    assert (folder / f"{name}{SUFFIX}").is_file()
    assert [e["module"] for e in build.cache_entries()] == [name]


@pytest.mark.skipif(not hasattr(os, "getuid"), reason="POSIX ownership")
def test_a_shared_temporary_folder_is_never_trusted(monkeypatch, tmp_path, fresh_decisions):
    # Anyone may write to a folder others can write: it could hold anyone's module.
    shared = fresh_decisions / f"robomodel-kernels-{os.getuid()}"
    shared.mkdir()
    shared.chmod(0o777)
    monkeypatch.setenv(build.CACHE_ENV, str(a_file_in_its_place(tmp_path / "cache")))
    with pytest.warns(RuntimeWarning):
        folder = build.cache_dir()
    assert folder != shared and folder.parent == fresh_decisions
    assert stat.S_IMODE(folder.stat().st_mode) == 0o700


def fake_entry(folder: Path, name: str, *, so: bool = True, c: bool = True, meta=None) -> None:
    if so:
        (folder / f"{name}{SUFFIX}").write_bytes(b"\x7fELF" + bytes(100))
    if c:
        (folder / f"{name}.c").write_text("/* C */\n")
    if meta is not None:
        (folder / f"{name}.json").write_text(meta if isinstance(meta, str) else json.dumps(meta))


def test_incomplete_entries_are_listed_and_cleared_with_what_builds_left(tmp_path):
    fake_entry(tmp_path, "_robomodel_complete", meta={"robot": "mp5", "seconds": 1.5})
    fake_entry(tmp_path, "_robomodel_so_only", c=False)
    fake_entry(tmp_path, "_robomodel_c_only", so=False)
    fake_entry(tmp_path, "_robomodel_json_only", so=False, c=False, meta={"robot": "x"})
    fake_entry(tmp_path, "_robomodel_bad_json", meta="{not json")
    old = time.time() - 3600
    for stray in (".build-killed", ".build-just-made", ".build-running"):
        (tmp_path / stray).mkdir()
        (tmp_path / stray / "_robomodel_x.c").write_text("/* half */")
    (tmp_path / "._robomodel_killed.json.1a2b3c4d.tmp").write_text("{")
    (tmp_path / "notes.txt").write_text("the user's, not the cache's")
    for stray in (".build-killed", ".build-running"):
        os.utime(tmp_path / stray, (old, old))

    entries = {e["module"]: e for e in build.cache_entries(tmp_path)}
    assert sorted(entries) == sorted(
        ["_robomodel_complete", "_robomodel_so_only", "_robomodel_c_only",
         "_robomodel_json_only", "_robomodel_bad_json"]
    )  # fmt: skip
    labels = {m: e["label"] for m, e in entries.items()}
    assert labels == {
        "_robomodel_complete": "mp5",
        "_robomodel_so_only": "incomplete entry (no .json)",
        "_robomodel_c_only": "incomplete entry (no .json)",
        "_robomodel_json_only": "incomplete entry (no module)",
        "_robomodel_bad_json": "incomplete entry (unreadable .json)",
    }
    assert [m for m, e in entries.items() if e["complete"]] == ["_robomodel_complete"]
    assert entries["_robomodel_complete"]["bytes"] == 104 + 8 + len(
        json.dumps({"robot": "mp5", "seconds": 1.5})
    )
    assert entries["_robomodel_so_only"]["files"] == [f"_robomodel_so_only{SUFFIX}"]

    if build.fcntl is None:
        pytest.skip("no file locks here: a running build is not told from a killed one")
    import fcntl

    with open(tmp_path / ".build-running" / "build.lock", "w") as held:
        fcntl.flock(held, fcntl.LOCK_EX)  # a build in another process
        assert build.clear_cache(tmp_path) == 5
    left = sorted(p.name for p in tmp_path.iterdir())
    assert left == [".build-just-made", ".build-running", "cache.lock", "notes.txt"]


LONG = "6000*sin(t) + " + " + ".join(f"{k}*cos({k}*t)*qd{k % 5}" for k in range(1, 90))


@pytest.mark.parametrize(
    "meta, label",
    [
        ({"forces": ["6000*sin(t)", "1000", LONG, "0", "0"]}, "forces: 6000*sin(t), 1000, … (5)"),
        ({"forces": [LONG]}, "forces: " + LONG[:47] + "… (1)"),
        ({"forces": ["-qd0", "0"]}, "forces: -qd0, 0 (2)"),
        ({"robot": "mp5", "dof": 5}, "mp5"),
        ({"robot": "r" * 100}, "r" * 59 + "…"),
        ({"x": 1}, "unnamed build"),
    ],
)
def test_every_label_is_short(tmp_path, meta, label):
    # The CLI prints one line per entry: a force kernel is not listed by its expressions.
    assert len(LONG) > 1500
    fake_entry(tmp_path, "_robomodel_force_x", meta=meta)
    (entry,) = build.cache_entries(tmp_path)
    assert entry["label"] == label and len(entry["label"]) <= build.LABEL_WIDTH == 60


BUILD_ONE = """
import sys
from robomodel.compiled import kernel_cache as build
name, folder, source = sys.argv[1], sys.argv[2], sys.stdin.read()
print(build.build_module(name, source, __import__("pathlib").Path(folder)).answer)
"""


@needs_cc
def test_concurrent_builds_of_one_entry_leave_a_sound_entry(tmp_path):
    name = "_robomodel_test_race"
    runs = [
        subprocess.Popen(
            [sys.executable, "-c", BUILD_ONE, name, str(tmp_path)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )  # fmt: skip
        for _ in range(6)
    ]
    for p in runs:
        p.stdin.write(MODULE.replace("NAME", name))
        p.stdin.close()
    for p in runs:
        assert p.wait(timeout=120) == 0, p.stderr.read()
        assert p.stdout.read().strip() == "42"
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the entry's files agree: no "damaged" warning
        assert build.cached_module(name, tmp_path).answer == 42
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        ["cache.lock", f"{name}.c", f"{name}.json", f"{name}{SUFFIX}"]
    )


@needs_cc
@pytest.mark.skipif(os.name != "posix", reason="permission bits are POSIX")
@pytest.mark.parametrize("mask, data, module", [(0o022, 0o644, 0o755), (0o077, 0o600, 0o700)])
def test_cache_files_get_the_users_normal_permissions(tmp_path, mask, data, module):
    previous = os.umask(mask)
    try:
        so = small_entry(tmp_path / "cache")
    finally:
        os.umask(previous)
    modes = {p.name: stat.S_IMODE(p.stat().st_mode) for p in so.parent.iterdir()}
    name = so.name.split(".")[0]
    assert modes == {so.name: module, f"{name}.c": data, f"{name}.json": data, "cache.lock": data}


def test_an_alias_names_an_entry_is_no_entry_and_is_cleared(tmp_path):
    name = "_robomodel_aliastarget"
    build.build_module(name, MODULE.replace("NAME", name), tmp_path, info={"robot": "x"})
    assert build.alias_target("_robomodel_alias", tmp_path) is None
    build.write_alias("_robomodel_alias", name, tmp_path)
    assert build.alias_target("_robomodel_alias", tmp_path) == name
    assert [e["module"] for e in build.cache_entries(tmp_path)] == [name]  # not an entry
    (tmp_path / "_robomodel_bad.alias").write_text("../../elsewhere\n")
    assert build.alias_target("_robomodel_bad", tmp_path) is None  # only names of the cache
    assert build.clear_cache(tmp_path) == 1
    assert not list(tmp_path.glob("_robomodel_*"))
