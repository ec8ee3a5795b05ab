"""Controller-ready code of a robot's model: standalone C, Python and Octave/MATLAB.

The exported code needs nothing of robomodel at run time. Every language prints the same
kernel plan (:mod:`robomodel.compiled.kernel_plan`: the formulas of robomodel's own
compiled model) and offers the same functions (:data:`robomodel.export.interface.FUNCTIONS`).

Examples
--------
>>> from robomodel.description.robot_file import load_robot
>>> sorted(export_files(load_robot("mp5"), "c"))
['Makefile', 'example.c', 'mp5.c', 'mp5.h']
"""

from __future__ import annotations

from robomodel.description.robot import Robot

__all__ = ["LANGUAGES", "export_files"]

LANGUAGES = ("c", "python", "octave")


def export_files(robot: Robot, lang: str, *, name: str | None = None) -> dict[str, str]:
    """The files of ``robot``'s model as standalone code, file name → text.

    Parameters
    ----------
    robot
        The description; every parameter must be numeric.
    lang : {"c", "python", "octave"}
        C99 (``NAME.h``, ``NAME.c``, ``example.c``, ``Makefile``), Python with numpy
        (``NAME.py``) or Octave/MATLAB (``NAME_<function>.m``).
    name
        The identifier of the code (default: the robot's name made one).

    Raises
    ------
    ValueError
        An unknown language, a parameter still symbolic, or a name that is not an
        identifier.
    """
    from robomodel.export.interface import prepare

    if lang not in LANGUAGES:
        raise ValueError(f"lang must be one of {', '.join(LANGUAGES)}, not {lang!r}")
    model = prepare(robot, name=name)
    if lang == "c":
        from robomodel.export.c_code import c_files

        return c_files(model)
    if lang == "python":
        from robomodel.export.python_code import python_files

        return python_files(model)
    from robomodel.export.octave_code import octave_files

    return octave_files(model)
