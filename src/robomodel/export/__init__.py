"""Controller-ready code of a robot's model: standalone C, Python and Octave/MATLAB, and
CasADi graphs.

The exported code needs nothing of robomodel at run time. Every language prints the same
kernel plan (:mod:`robomodel.compiled.kernel_plan`: the formulas of robomodel's own
compiled model) and offers the same functions (:data:`robomodel.export.interface.FUNCTIONS`);
C, Python and Octave also the dynamics' derivatives
(:data:`robomodel.export.interface.DERIVATIVES`), which CasADi takes from its own graphs.

Examples
--------
>>> from robomodel.description.robot_file import load_robot
>>> sorted(export_files(load_robot("mp5"), "c"))
['Makefile', 'example.c', 'mp5.c', 'mp5.h']
"""

from __future__ import annotations

from pathlib import Path

from robomodel.core.errors import Error
from robomodel.core.files import atomic_write_text
from robomodel.description.robot import Robot

__all__ = ["LANGUAGES", "MANIFEST", "ExportError", "export_files", "write_export"]

LANGUAGES = ("c", "python", "octave", "casadi")
"""The languages of :func:`export_files` (the choices of ``robomodel export --lang``)."""


class ExportError(Error, ValueError):
    """A model that cannot be exported as asked; the message names the argument and why."""


MANIFEST = ".robomodel-export"
"""The file in an export's folder that lists what robomodel wrote there."""


def export_files(
    robot: Robot, lang: str, *, name: str | None = None, derivatives: bool = True
) -> dict[str, str]:
    """The files of ``robot``'s model as standalone code, file name → text.

    Parameters
    ----------
    robot
        The description; every parameter must be numeric.
    lang : {"c", "python", "octave", "casadi"}
        C99 (``NAME.h``, ``NAME.c``, ``example.c``, ``Makefile``), Python with numpy
        (``NAME.py``), Octave/MATLAB (``NAME_<function>.m``) or a Python module of CasADi
        ``casadi.Function`` graphs (``NAME.py``; importing it needs ``casadi``).
    name
        The identifier of the code (default: the robot's name made one).
    derivatives
        C, Python and Octave: also ``NAME_inverse_dynamics_derivatives`` and
        ``NAME_forward_dynamics_derivatives`` (:data:`~robomodel.export.interface.DERIVATIVES`;
        about 3 s more for a 7-axis arm). CasADi differentiates its graphs itself.

    Raises
    ------
    ExportError
        An unknown language, a parameter still symbolic, or a name that is not an
        identifier.
    """
    from robomodel.export.interface import export_model

    if lang not in LANGUAGES:
        raise ExportError(f"must be one of {', '.join(LANGUAGES)}, not {lang!r}", argument="lang")
    model = export_model(robot, name=name, derivatives=derivatives and lang != "casadi")
    if lang == "c":
        from robomodel.export.c_code import c_files

        return c_files(model)
    if lang == "python":
        from robomodel.export.python_code import python_files

        return python_files(model)
    if lang == "casadi":
        from robomodel.export.casadi_code import casadi_files

        return casadi_files(model)
    from robomodel.export.octave_code import octave_files

    return octave_files(model)


def write_export(files: dict[str, str], folder: str | Path) -> list[Path]:
    """Write an export's files into ``folder``, leaving every other file there alone.

    Code is a place people add their own files to (a controller beside the exported
    Makefile, its build products), so the folder is never replaced as a whole: each file is
    written atomically in place, and the folder's :data:`MANIFEST` keeps the names robomodel
    wrote, so that a later export may replace those — and only those.

    Raises
    ------
    ExportError
        ``folder`` is a file, or holds a file of one of the export's names that robomodel did
        not write (a Makefile of the user's own): the message names them.
    """
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise ExportError(f"{str(folder)[:200]} exists and is not a folder", argument="folder")
    manifest = folder / MANIFEST
    ours = set(manifest.read_text(encoding="utf-8").split()) if manifest.is_file() else set()
    clashes = sorted(name for name in files if (folder / name).exists() and name not in ours)
    if clashes:
        raise ExportError(
            f"{str(folder)[:200]} holds {', '.join(clashes)}, which robomodel did not "
            "write; choose another folder or move them",
            argument="folder",
        )
    folder.mkdir(parents=True, exist_ok=True)
    written = [atomic_write_text(folder / name, text) for name, text in files.items()]
    atomic_write_text(manifest, "\n".join(sorted(ours | set(files))) + "\n")
    return written
