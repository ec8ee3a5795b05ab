"""The vocabulary shared by the compiled integrator and its Python callers: why a run ended
(:class:`Status`) and how the forces are handed over (:class:`ForceKind`).

Both are defined here once. :func:`c_enums` renders them as C ``enum`` declarations, which
:func:`robomodel.compiled.codegen.runtime_source` pastes into the runtime ``csrc/runtime.c``
(marker ``@INTEGRATOR_ENUMS@``), so the numbers the C code returns and the ones Python reads
cannot drift apart. A member's C name is its class prefix and its name: ``STATUS_COMPLETED``,
``FORCE_CONSTANT``.

Examples
--------
>>> Status(3).text
'velocity limit'
>>> Status.VELOCITY_LIMIT.c_name
'STATUS_VELOCITY_LIMIT'
>>> print(c_enums().splitlines()[-1])
enum { FORCE_CONSTANT = 0, FORCE_C = 1, FORCE_PYTHON = 2 };
"""

from __future__ import annotations

from enum import IntEnum

__all__ = ["ForceKind", "Status", "c_enum", "c_enums"]


class Status(IntEnum):
    """Why an integration ended; ``text`` is how :class:`~robomodel.studies.trajectory
    .Trajectory` reports it (``"completed"``, ``"velocity limit"``, ...)."""

    text: str

    def __new__(cls, value: int, text: str) -> Status:
        member = int.__new__(cls, value)
        member._value_ = value
        member.text = text
        return member

    COMPLETED = 0, "completed"
    LOWER_LIMIT = 1, "lower limit"
    UPPER_LIMIT = 2, "upper limit"
    VELOCITY_LIMIT = 3, "velocity limit"
    FORCE_LIMIT = 4, "force limit"
    NON_FINITE_STATE = 5, "non-finite state"
    SINGULAR_MASS_MATRIX = 6, "singular mass matrix"
    STEP_SIZE_TOO_SMALL = 7, "step size too small"
    FORCE_ERROR = 8, "force error"
    INTERRUPTED = 9, "interrupted"
    PROGRESS_ERROR = 10, "progress error"
    # The step budget (``max_steps``) ran out before ``t_end``: a motion too fast, too stiff
    # or sticking for its steps to reach the end in reasonable time.
    STEP_BUDGET = 11, "step budget"

    @property
    def c_name(self) -> str:
        """The name of this status in the generated C (``STATUS_<NAME>``)."""
        return f"STATUS_{self.name}"


class ForceKind(IntEnum):
    """How the integrator gets the generalized forces: a constant vector, a compiled C
    function (a capsule from :func:`robomodel.compiled.force_module.compile_forces`), or a Python
    callable ``Q(t, q, qd)``."""

    CONSTANT = 0
    C = 1
    PYTHON = 2

    @property
    def c_name(self) -> str:
        """The name of this kind in the generated C (``FORCE_<NAME>``)."""
        return f"FORCE_{self.name}"


def c_enum(members: type[Status] | type[ForceKind]) -> str:
    """One C ``enum { NAME = value, ... };`` line with every member of ``members``."""
    body = ", ".join(f"{m.c_name} = {int(m)}" for m in members)
    return f"enum {{ {body} }};"


def c_enums() -> str:
    """The C declarations of :class:`Status` and :class:`ForceKind`, one ``enum`` a line."""
    return "\n".join(c_enum(members) for members in (Status, ForceKind))
