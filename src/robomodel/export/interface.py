"""What every export holds: the functions, their arguments, shapes and units, and the plan.

One :class:`ExportModel` is prepared per robot (the derivation, and the choice of the
fewest-operations formulation of each kernel, :func:`~robomodel.compiled.kernel_plan.plan_kernels`);
the C, Python and Octave writers print the same plan, so the three compute by the same
formulas as robomodel's own compiled model. :data:`FUNCTIONS` is the one list of the
exported functions: each writer documents and emits exactly these.

Examples
--------
>>> from robomodel.description.robot_file import load_robot
>>> model = export_model(load_robot("mp5"))
>>> model.name, model.n, model.joints[0]
('mp5', 5, Joint(label='q1', kind='revolute', unit='rad', force_unit='N·m'))
>>> identifier("KUKA KR5 sixx R650")
'kuka_kr5_sixx_r650'
>>> identifier("3dof")
'robot_3dof'
"""

from __future__ import annotations

import keyword
import re
import sys
import unicodedata
from dataclasses import dataclass

import sympy as sp

from robomodel.compiled.kernel_plan import Kernel, KernelPlan, Target, plan_kernels, variables
from robomodel.core.version import __version__
from robomodel.description.robot import Robot
from robomodel.export import ExportError
from robomodel.symbolic.lagrange import SymbolicModel
from robomodel.symbolic.spatial_derivatives import inverse_dynamics_derivatives

__all__ = [
    "DERIVATIVES",
    "Derivative",
    "FUNCTIONS",
    "MAX_NAME",
    "ExportModel",
    "Function",
    "Joint",
    "identifier",
    "name_problem",
    "export_model",
    "printable",
]

# C keywords and names a header must not take (besides Python's, which Octave shares most of).
_RESERVED_WORDS = """
    auto break case char const continue default do double else enum extern float for goto if
    inline int long register restrict return short signed sizeof static struct switch
    typedef union unsigned void volatile while end function numpy np math
"""
_RESERVED = frozenset(_RESERVED_WORDS.split())
# The Python export is a module NAME.py: a name of the standard library or of a package the
# field imports would shadow it for every script beside the file (`import os` would load it).
_COMMON_MODULES = (
    "numpy scipy sympy matplotlib pandas casadi pinocchio pin mujoco torch jax robomodel "
    "example_robot_data toppra trimesh dask pyarrow pytest setuptools pip"
)
_SHADOWED = frozenset(sys.stdlib_module_names) | frozenset(_COMMON_MODULES.split(" "))


MAX_NAME = 40
"""The longest identifier :func:`identifier` makes (MATLAB's limit is 63 characters)."""


def name_problem(name: str) -> str | None:
    """Why ``name`` cannot prefix exported code, or ``None`` where it can.

    Examples
    --------
    >>> name_problem("arm"), name_problem("k_arm")
    (None, "it would clash with the code's own k_* kernels (try 'robot_k_arm')")
    """
    if not re.fullmatch(r"[a-z][a-z0-9_]*", name) or keyword.iskeyword(name):
        return (
            f"it is not a lower-case identifier of C, Python and Octave (try {identifier(name)!r})"
        )
    if name in _RESERVED:
        return f"it is a reserved word (try {identifier(name)!r})"
    if name in _SHADOWED:
        return (
            f"the Python module {name}.py would shadow Python's own '{name}' for the scripts "
            f"beside it (try {identifier(name)!r})"
        )
    if name == "k" or name.startswith("k_"):
        return f"it would clash with the code's own k_* kernels (try {identifier(name)!r})"
    if name == "example":
        return f"the C export's example.c has that name (try {identifier(name)!r})"
    if len(name) > MAX_NAME:
        return f"it is longer than {MAX_NAME} characters (MATLAB's names stop at 63)"
    return None


def printable(text: str) -> str:
    """``text`` with every control or invisible format character replaced by ``?``: a robot
    file's names go into comments and docstrings of the exported code."""
    return "".join(
        "?" if unicodedata.category(c)[0] == "C" or unicodedata.category(c) in ("Zl", "Zp") else c
        for c in text
    )


def identifier(name: str) -> str:
    """``name`` made a C, Python and Octave identifier: ASCII letters, digits and ``_``,
    lower case, not starting with a digit, no keyword (``robot_`` is put in front where it
    would), at most :data:`MAX_NAME` characters."""
    text = unicodedata.normalize("NFKD", name).encode("ascii", "ignore").decode()
    text = re.sub(r"[^0-9A-Za-z]+", "_", text).strip("_").lower()
    clash = text in ("k", "example") or text.startswith("k_")  # the code's own names
    clash = clash or text in _SHADOWED
    if not text or text[0].isdigit() or text in _RESERVED or keyword.iskeyword(text) or clash:
        text = f"robot_{text}".rstrip("_")
    # MATLAB names are at most 63 characters, and NAME_potential_energy adds 17.
    return text[:MAX_NAME].rstrip("_")


@dataclass(frozen=True)
class Joint:
    """One joint as the exported code documents it."""

    label: str
    kind: str
    unit: str
    force_unit: str


@dataclass(frozen=True)
class Function:
    """One exported function.

    Attributes
    ----------
    name : str
        Its name after the robot's prefix (``mass_matrix`` → ``mp5_mass_matrix`` in C).
    inputs : tuple of str
        Its arguments, each a vector of n joint values: ``q``, ``qd``, ``qdd``, ``tau``.
    output : str
        The name of its result.
    shape : tuple of str
        The result's shape, in terms of ``n`` (row-major).
    summary : str
        What it computes, with units.
    """

    name: str
    inputs: tuple[str, ...]
    output: str
    shape: tuple[str, ...]
    summary: str


FUNCTIONS: tuple[Function, ...] = (
    Function(
        "mass_matrix",
        ("q",),
        "M",
        ("n", "n"),
        "M(q), the joint-space inertia matrix (rotor inertia included): kg·m², kg·m, kg",
    ),
    Function(
        "coriolis",
        ("q", "qd"),
        "C",
        ("n", "n"),
        "C(q, qd), the Coriolis and centrifugal matrix (Christoffel symbols): "
        "C qd are the velocity terms, and dM/dt - 2 C is skew",
    ),
    Function(
        "gravity",
        ("q",),
        "g",
        ("n",),
        "g(q) = dP/dq, the gravity forces: N·m for a revolute joint, N for a prismatic one",
    ),
    Function(
        "friction",
        ("qd",),
        "F",
        ("n",),
        "F(qd) = viscous qd + coulomb sign(qd), the joints' friction (zero without)",
    ),
    Function("bias", ("q", "qd"), "h", ("n",), "h(q, qd) = C qd + g + F, every force but M qdd"),
    Function(
        "inverse_dynamics",
        ("q", "qd", "qdd"),
        "tau",
        ("n",),
        "tau = M qdd + C qd + g + F, the generalized forces that give the acceleration qdd",
    ),
    Function(
        "forward_dynamics",
        ("q", "qd", "tau"),
        "qdd",
        ("n",),
        "qdd = M^-1 (tau - h), the acceleration under the generalized forces tau: rad/s², m/s²",
    ),
    Function(
        "tool_frame",
        ("q",),
        "T",
        ("4", "4"),
        "A_0n times the tool's transform: the tool frame in O_0 (rotation, position in m)",
    ),
    Function("tool_point", ("q",), "p", ("3",), "the tool point in O_0, m"),
    Function(
        "jacobian",
        ("q",),
        "J",
        ("6", "n"),
        "the geometric Jacobian of the tool point in O_0: rows 0-2 its linear velocity "
        "(m/s), rows 3-5 the last link's angular velocity (rad/s), per unit joint velocity",
    ),
    Function(
        "jacobian_dot_qd",
        ("q", "qd"),
        "Jdqd",
        ("6",),
        "Jdot(q, qd) qd, the acceleration at qdd = 0 without gravity in the Jacobian's rows: "
        "rows 0-2 the tool point's (m/s²), rows 3-5 the last link's angular acceleration "
        "(rad/s²), in O_0, so that the tool's acceleration is J qdd + Jdot qd",
    ),
    Function("link_frames", ("q",), "A", ("n", "4", "4"), "the link frames A_01 ... A_0n in O_0"),
    Function("potential_energy", ("q",), "P", ("1",), "P(q), the potential energy, J"),
)


@dataclass(frozen=True)
class Derivative:
    """One exported function of the dynamics' derivatives (row i: output i, column j:
    input j; see docs/derivatives.md).

    Attributes
    ----------
    name : str
        Its name after the robot's prefix.
    inputs : tuple of str
        Its arguments, each a vector of n joint values.
    outputs : tuple of str
        Its results, each an n × n matrix (row-major in C).
    summary : str
        What it computes, with units.
    """

    name: str
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    summary: str


DERIVATIVES: tuple[Derivative, ...] = (
    Derivative(
        "inverse_dynamics_derivatives",
        ("q", "qd", "qdd"),
        ("dtau_dq", "dtau_dqd"),
        "dtau/dq and dtau/dqd at (q, qd, qdd), row i output tau_i, column j input q_j | qd_j "
        "(N·m/rad, N·m·s/rad ... by the joints' kinds); dtau/dqdd is M. Viscous friction is "
        "on dtau/dqd's diagonal; Coulomb friction c sign(qd) contributes 0",
    ),
    Derivative(
        "forward_dynamics_derivatives",
        ("q", "qd", "tau"),
        ("dqdd_dq", "dqdd_dqd", "Minv"),
        "dqdd/dq = -M^-1 dtau/dq and dqdd/dqd = -M^-1 dtau/dqd at qdd = M^-1 (tau - h), and "
        "dqdd/dtau = M^-1 (1/s², 1/s, 1/(kg·m²) ... by the joints' kinds)",
    ),
)
"""The derivatives every export but CasADi's holds where asked (``derivatives=True``, the
default): CasADi differentiates its graphs itself."""


def derivative_kernel(robot: Robot) -> Kernel:
    """``∂τ/∂q`` (targets ``("dq", i*n + j)``) and ``∂τ/∂q̇`` (``("dqd", i*n + j)``) of the
    resolved, numeric ``robot`` as one straight-line kernel, structural zeros left out (the
    caller zeroes both arrays): the derivatives of the Newton–Euler pass by composite bodies
    (:func:`robomodel.symbolic.spatial_derivatives.inverse_dynamics_derivatives`), the same
    kernel :mod:`robomodel.compiled.derivatives_module` compiles."""
    code = inverse_dynamics_derivatives(robot, prefix="_d")
    outputs = code.outputs("q", "dq") + code.outputs("qd", "dqd")
    return Kernel(outputs, code.definitions, regroup=False)


@dataclass(frozen=True)
class ExportModel:
    """A robot ready to be written as code.

    Attributes
    ----------
    name : str
        The robot's name as an identifier: the prefix of every C function, the Python
        module's name, the prefix of the ``.m`` files.
    robot : Robot
        The description, resolved (every parameter numeric).
    plan : KernelPlan
        The kernels, each by its fewest-operations formulation.
    symbolic : SymbolicModel
        The derivation the plan comes from.
    joints : tuple of Joint
        Label, kind and units of each joint, in order.
    derivatives : Kernel or None
        ∂τ/∂q and ∂τ/∂q̇ (:func:`derivative_kernel`), where asked for: the writers then
        add the functions of :data:`DERIVATIVES`.
    """

    name: str
    robot: Robot
    plan: KernelPlan
    symbolic: SymbolicModel
    joints: tuple[Joint, ...]
    derivatives: Kernel | None = None

    @property
    def n(self) -> int:
        """Degrees of freedom."""
        return self.plan.n

    @property
    def variables(self) -> dict[sp.Symbol, Target]:
        """Where each input symbol is read from (``q2 → ("q", 1)``, 0-based)."""
        return variables(self.symbolic)

    def description(self) -> list[str]:
        """Lines that say what the code is, for the head of every file (no comment marks)."""
        joints = "1 joint" if self.n == 1 else f"{self.n} joints"
        lines = [
            f"{printable(self.robot.name)}: {joints}, generated by robomodel {__version__} "
            f"from {printable(self.robot.source)}.",
            "Standalone: needs nothing of robomodel to run. SI units throughout.",
            "Joints (q: rad | m; qd: rad/s | m/s; qdd: rad/s² | m/s²; tau: N·m | N):",
        ]
        for k, j in enumerate(self.joints):
            label = printable(j.label)
            lines.append(f"  {k + 1}. {label}: {j.kind}, {j.unit}, force in {j.force_unit}")
        g = ", ".join(f"{float(sp.sympify(v)):g}" for v in self.robot.gravity)
        lines.append(f"Gravity in O_0: ({g}) m/s².")
        return lines


def export_model(
    robot: Robot,
    *,
    name: str | None = None,
    simplify: str = "auto",
    derivatives: bool = True,
) -> ExportModel:
    """Derive ``robot`` and plan its kernels for export.

    Parameters
    ----------
    robot
        The description; every parameter must be numeric.
    name
        The identifier of the code (default: the robot's name, made one by
        :func:`identifier`).
    simplify : {"auto", "fourier", "none"}
        The symbolic form (see :class:`~robomodel.symbolic.lagrange.SymbolicModel`).
    derivatives
        Also derive ∂τ/∂q and ∂τ/∂q̇ (:func:`derivative_kernel`: about 3 s more for a
        7-axis arm), for the functions of :data:`DERIVATIVES`; the CasADi export, which
        differentiates its own graphs, asks for none.

    Raises
    ------
    ExportError
        If a parameter is still symbolic, or ``name`` is not an identifier.
    """
    resolved = robot.resolved()
    resolved.require_numeric()
    if name is None:
        name = identifier(resolved.name)
    elif name_problem(name) is not None:
        raise ExportError(f"{name!r}: {name_problem(name)}", argument="name")
    symbolic = SymbolicModel(resolved, simplify=simplify)
    plan = plan_kernels(symbolic, tool_frame=True)
    joints = tuple(
        Joint(
            label=link.joint.label or link.joint.name,
            kind=link.joint.kind,
            unit="rad" if link.joint.kind == "revolute" else "m",
            force_unit="N·m" if link.joint.kind == "revolute" else "N",
        )
        for link in resolved.links
    )
    return ExportModel(
        name=name,
        robot=resolved,
        plan=plan,
        symbolic=symbolic,
        joints=joints,
        derivatives=derivative_kernel(resolved) if derivatives else None,
    )
