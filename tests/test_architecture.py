"""The package's shape, checked from its source: the layers import only downwards, no module
reads another's private names, modules stay small, and the public API is complete."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import robomodel

PACKAGE = Path(robomodel.__file__).resolve().parent
# The pipeline, lowest first: a module may import its own layer and the ones before it.
LAYERS = [
    "core",
    "description",
    "symbolic",
    "numeric",
    "compiled",
    "export",
    "studies",
    "analytic",
    "reports",
    "paper",
    "cli",
]
MAX_LINES = 650


def _modules() -> list[Path]:
    return sorted(p for p in PACKAGE.rglob("*.py") if "__pycache__" not in p.parts)


def _name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _layer(module: str) -> int | None:
    """The layer index of ``robomodel.<layer>...``; ``None`` for the package itself."""
    parts = module.split(".")
    if parts[0] != "robomodel" or len(parts) == 1:
        return None
    return LAYERS.index(parts[1])


def _imports(tree: ast.AST, module: str) -> list[tuple[int, str, list[str]]]:
    """``(line, imported module, names)`` for every import of robomodel, anywhere in a file
    (function-level imports included)."""
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name, []) for a in node.names if a.name.startswith("robomodel")]
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: resolve against this module's package
                base = module.split(".")[: -node.level]
                target = ".".join([*base, node.module] if node.module else base)
            else:
                target = node.module or ""
            if target.startswith("robomodel"):
                out.append((node.lineno, target, [a.name for a in node.names]))
    return out


MODULES = _modules()
assert len(MODULES) > 40, "the package's modules were not found"  # else every check passes


def test_every_module_belongs_to_a_layer():
    for path in MODULES:
        name = _name(path)
        if name == "robomodel":
            continue
        assert name.split(".")[1] in LAYERS, f"{name} is in no layer of {LAYERS}"


@pytest.mark.parametrize("path", MODULES, ids=_name)
def test_no_import_goes_up_the_layers(path):
    module = _name(path)
    own = _layer(module)
    if own is None:  # robomodel/__init__.py: the public API may name every layer
        return
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for line, target, names in _imports(tree, module):
        if target == "robomodel":  # `from robomodel import x` names the top package
            pytest.fail(f"{module}:{line} imports the top-level package ({names})")
        layer = _layer(target)
        assert layer is not None and layer <= own, (
            f"{module}:{line} ({LAYERS[own]}) imports {target} ({LAYERS[layer]}), a higher layer"
        )


@pytest.mark.parametrize("path", MODULES, ids=_name)
def test_no_module_reads_another_modules_private_names(path):
    module = _name(path)
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for line, target, names in _imports(tree, module):
        private = [n for n in names if n.startswith("_") and not n.startswith("__")]
        assert not private, f"{module}:{line} imports private {private} from {target}"
    # Attribute reads such as `model._M_canonical` or `self.model._frames` on anything but
    # self/cls themselves, and getattr/hasattr/setattr with a private name: a read of another
    # object's internals.
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and _private(node.attr):
            owner = node.value
            own = isinstance(owner, ast.Name) and owner.id in ("self", "cls")
            parent = isinstance(owner, ast.Call) and getattr(owner.func, "id", "") == "super"
            if not (own or parent):
                pytest.fail(f"{module}:{node.lineno} reads {ast.unparse(node)}")
        if (
            isinstance(node, ast.Call)
            and getattr(node.func, "id", "") in ("getattr", "hasattr", "setattr")
            and len(node.args) >= 2
            and isinstance(node.args[1], ast.Constant)
            and isinstance(node.args[1].value, str)
            and _private(node.args[1].value)
            and not (isinstance(node.args[0], ast.Name) and node.args[0].id in ("self", "cls"))
        ):
            pytest.fail(f"{module}:{node.lineno} reads {ast.unparse(node)}")


def _private(name: str) -> bool:
    # _x is private; __dunder__ and enum's _value_/_name_ are public by convention.
    return name.startswith("_") and not name.startswith("__") and not name.endswith("_")


@pytest.mark.parametrize("path", MODULES, ids=_name)
def test_modules_stay_small(path):
    lines = len(path.read_text(encoding="utf-8").splitlines())
    assert lines <= MAX_LINES, f"{_name(path)} has {lines} lines (at most {MAX_LINES})"


def test_no_two_modules_share_a_file_name():
    # A name says what a module is: newton_euler.py in two layers (the symbolic pass and the
    # numeric reference) made every import, traceback and review ambiguous.
    seen: dict[str, list[str]] = {}
    for path in MODULES:
        if path.name not in ("__init__.py", "__main__.py"):
            seen.setdefault(path.name, []).append(_name(path))
    shared = {name: where for name, where in seen.items() if len(where) > 1}
    assert not shared, f"modules sharing a file name: {shared}"


def test_the_public_api_resolves_and_is_documented():
    for name in robomodel.__all__:
        value = getattr(robomodel, name)
        if name != "__version__":
            assert value.__doc__, f"robomodel.{name} has no docstring"
    assert sorted(dir(robomodel)) == sorted(robomodel.__all__)
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        _ = robomodel.nope


MAX_FUNCTION_LINES = 120


def test_no_function_is_over_120_lines():
    """Every function and method, from its ``def`` to its last line (docstring included),
    fits in MAX_FUNCTION_LINES lines (issue 22): a longer one is split into steps."""
    long = []
    for path in MODULES:
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                lines = node.end_lineno - node.lineno + 1
                key = (_name(path), node.name)
                if lines > MAX_FUNCTION_LINES:
                    long.append(f"{key[0]}.{key[1]} ({lines} lines)")
    assert not long, f"functions over {MAX_FUNCTION_LINES} lines: {long}"
