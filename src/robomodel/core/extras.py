"""Optional dependencies: a feature whose extra is not installed says how to install it.

The lean install (``pip install robomodel``, what ``make run`` sets up) holds what the
paper's study and every verb but a sweep need. :data:`EXTRAS` names the packages left to an
extra of ``pyproject.toml``; :func:`install` (run when the package is imported) puts a finder
at the end of ``sys.meta_path``, consulted only after every other finder found nothing. When
robomodel's own code imports one of those packages and it is missing, the import raises
:class:`MissingExtra`, a :class:`robomodel.Error`: the command line shows one line naming the
``pip install`` to run and exits with status 2, instead of reporting a bug. Imports made by
other code (a library probing for ``pyarrow``) still get ``None`` from the finder: they see a
missing package as usual.

Examples
--------
>>> error = MissingExtra("pyarrow")
>>> print(error)
writing a sweep's results (Parquet) needs the package 'pyarrow': pip install 'robomodel[sweep]'
>>> isinstance(error, ModuleNotFoundError), error.name
(True, 'pyarrow')
"""

from __future__ import annotations

import sys

from robomodel.core.errors import Error

__all__ = ["EXTRAS", "MissingExtra", "install"]

EXTRAS: dict[str, tuple[str, str]] = {
    "dask": ("sweep", "a sweep on several workers"),
    "distributed": ("sweep", "a sweep on a Dask cluster"),
    "pyarrow": ("sweep", "writing a sweep's results (Parquet)"),
    "mujoco": ("mjcf", "reading or writing MJCF (MuJoCo) files"),
    "casadi": ("casadi", "building a model's CasADi functions"),
    "trimesh": ("view", "drawing a URDF's meshes in the 3D view"),
}
"""Top-level module → (the extra of ``pyproject.toml`` that installs it, what needs it)."""


class MissingExtra(Error, ModuleNotFoundError):
    """A package of an optional extra that robomodel's code needs is not installed.

    Parameters
    ----------
    module
        The missing top-level module, a key of :data:`EXTRAS`.
    """

    def __init__(self, module: str) -> None:
        extra, feature = EXTRAS[module]
        super().__init__(
            f"{feature} needs the package {module!r}: pip install 'robomodel[{extra}]'"
        )
        self.name = module


def _asked_by_robomodel() -> bool:
    """Whether the import under way is a statement in robomodel's own code."""
    import inspect  # only when a package is missing

    frame = inspect.currentframe()
    while frame is not None:  # past this module and the import machinery (importlib.*)
        name = frame.f_globals.get("__name__", "")
        if name != __name__ and name != "importlib" and not name.startswith("importlib."):
            return name == "robomodel" or name.startswith("robomodel.")
        frame = frame.f_back
    return False


class _ExtrasFinder:
    """The last finder of ``sys.meta_path``: a missing extra becomes a :class:`MissingExtra`."""

    @staticmethod
    def find_spec(fullname: str, path: object = None, target: object = None) -> None:
        if fullname in EXTRAS and _asked_by_robomodel():
            raise MissingExtra(fullname)
        return None


def install() -> None:
    """Put the finder at the end of ``sys.meta_path`` (once)."""
    if not any(isinstance(f, _ExtrasFinder) for f in sys.meta_path):
        sys.meta_path.append(_ExtrasFinder())
