"""The fingerprint of a robot: a canonical text of everything its kernels depend on, the
part of a compiled model's cache key (and of the regressor's, the derivatives', a sweep's)
that the description contributes."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

import sympy as sp

from robomodel.description.robot import Robot

__all__ = ["NOT_IN_KERNELS", "robot_fingerprint"]


# The fields of the description that no kernel depends on: text for people, the joints'
# limits (inputs of the integrator, not of the kernels) and what ``resolved()`` has already
# put in place (the parameters). Every other field is in the fingerprint, a field added
# later too: forgetting one can only cost a rebuild, never hand back stale kernels.
NOT_IN_KERNELS = frozenset(
    {
        ("Robot", "name"),
        ("Robot", "description"),
        ("Robot", "source"),
        ("Robot", "parameters"),
        ("Link", "limits"),
        ("Joint", "label"),
        ("Joint", "direction"),
    }
)


def robot_fingerprint(robot: Robot) -> str:
    """A canonical text of everything in ``robot`` that the dynamics depend on: every field
    of its dataclasses (links, joints, transforms, frames ...) except
    :data:`NOT_IN_KERNELS`, numbers as sympy's ``srepr``.

    >>> from robomodel.description.robot_file import load_robot
    >>> robot_fingerprint(load_robot("mp5")).startswith("Robot(links=(Link(name=")
    True
    """
    return _canonical(robot.resolved())


def _canonical(value: object) -> str:
    """The text of a description's value: dataclasses field by field, sequences item by
    item, numbers and expressions exactly."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        cls = type(value).__name__
        fields = (
            f"{f.name}={_canonical(getattr(value, f.name))}"
            for f in dataclasses.fields(value)
            if (cls, f.name) not in NOT_IN_KERNELS
        )
        return f"{cls}({', '.join(fields)})"
    if isinstance(value, tuple | list):
        return "(" + ", ".join(_canonical(v) for v in value) + ")"
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{k!r}: {_canonical(v)}" for k, v in sorted(value.items())) + "}"
    if isinstance(value, str | bool) or value is None:
        return repr(value)
    return sp.srepr(sp.sympify(value))
