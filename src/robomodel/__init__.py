"""robomodel: the kinematic scheme of a serial robot turned into its mathematical model.

``import robomodel as rm`` gives the public API; each name is loaded on first use, so
importing the package (and starting the command line) stays quick.

The pipeline runs one way, one layer per subpackage: :mod:`robomodel.description` (robots
and robot files) → :mod:`robomodel.symbolic` (kinematics, Lagrange's equations, reductions,
printing) → :mod:`robomodel.compiled` (C kernels, cached on disk) → :mod:`robomodel.studies`
(simulation, control, planning, inverse kinematics) → :mod:`robomodel.analytic` (power
series, normal forms) → :mod:`robomodel.reports` (figures, results folders, HTML) →
:mod:`robomodel.paper` (the seed paper's study) → :mod:`robomodel.cli`.

Examples
--------
>>> import robomodel as rm
>>> robot = rm.load_robot("mp5")
>>> robot
<Robot mp5: 5 joints RRPRR>
>>> rm.SymbolicModel(robot).M[2, 2]  # the lift carries links 3-5, kg
70
>>> model = rm.compile_model(robot)
>>> traj = rm.simulate(model, [0, 0, 686.7, 0, 0], 1.0, samples=11)  # the lift held
>>> traj
<Trajectory mp5: 11 samples, 0 ≤ t ≤ 1 s, completed>
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

from robomodel.core.extras import install as _report_missing_extras
from robomodel.core.version import __version__

_report_missing_extras()  # a missing optional extra names its `pip install` (core/extras.py)

# name -> the module that defines it (the one home of each public name)
_API = {
    "Error": "robomodel.core.errors",
    "Robot": "robomodel.description.robot",
    "load_robot": "robomodel.description.robot_file",
    "parse_robot": "robomodel.description.robot_file",
    "perturbed_robot": "robomodel.description.variants",
    "with_payload": "robomodel.description.variants",
    "SymbolicModel": "robomodel.symbolic.lagrange",
    "closed_forms": "robomodel.symbolic.reductions",
    "render": "robomodel.symbolic.printing",
    "CompiledModel": "robomodel.compiled.model",
    "compile_model": "robomodel.compiled.model",
    "NumericModel": "robomodel.numeric.lambdified_model",
    "simulate": "robomodel.studies.simulation",
    "simulate_batch": "robomodel.studies.batch",
    "SweepSpec": "robomodel.studies.sweep",
    "ParameterRange": "robomodel.studies.sweep",
    "Trajectory": "robomodel.studies.trajectory",
    "solve_ik": "robomodel.studies.inverse_kinematics",
    "reach": "robomodel.studies.reach",
    "analyse": "robomodel.analytic.robot_analysis",
    "normal_form": "robomodel.analytic.normal_form",
    "run_reach": "robomodel.reports.reach_report",
    "write_analytic": "robomodel.reports.analytic",
    "write_simulation": "robomodel.reports.simulate",
    "write_sweep": "robomodel.reports.sweep_report",
    "run_study": "robomodel.paper.study",
}

__all__ = ["__version__", *_API]


def __getattr__(name: str) -> Any:
    module = _API.get(name)
    if module is None:
        raise AttributeError(f"module 'robomodel' has no attribute {name!r}")
    value = getattr(import_module(module), name)
    globals()[name] = value  # later lookups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
