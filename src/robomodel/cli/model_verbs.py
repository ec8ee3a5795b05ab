"""The options of the verbs that describe and compute one model: ``catalog``, ``cache``,
``import``, ``export-urdf``, ``export-mjcf``, ``export``, ``derive``, ``fk``, ``dynamics``,
``regressor``."""

from __future__ import annotations

from robomodel.cli.options import (
    Parser,
    Verb,
    choices,
    json_arg,
    robot_args,
    state_args,
)

__all__ = ["MODEL_VERBS"]


def _catalog(p: Parser) -> None:
    """The options of ``robomodel catalog``: none."""


def _cache(p: Parser) -> None:
    """The options of ``robomodel cache``."""
    p.add_argument("--clear", action="store_true", help="delete every cached build")


def _import(p: Parser) -> None:
    """The options of ``robomodel import``."""
    robot_args(p)
    p.add_argument(
        "-o", "--out", metavar="FILE", help="the .toml file to write (default: the terminal)"
    )
    p.add_argument(
        "--snap-angles",
        nargs="?",
        type=float,
        const=1e-9,  # robomodel.description.snap.DEFAULT_TOLERANCE
        default=None,
        metavar="TOL",
        help="write every constant rotation angle within TOL rad (default 1e-9) of a multiple "
        "of π/2 as that exact multiple (1.57079632679 as pi/2), so the model can take the "
        "compact canonical form; the header says what changed",
    )


def _export_urdf(p: Parser) -> None:
    """The options of ``robomodel export-urdf``."""
    robot_args(p)
    p.add_argument(
        "-o", "--out", metavar="FILE", help="the .urdf file to write (default: the terminal)"
    )


def _export_mjcf(p: Parser) -> None:
    """The options of ``robomodel export-mjcf``."""
    robot_args(p)
    p.add_argument(
        "-o", "--out", metavar="FILE", help="the .xml file to write (default: the terminal)"
    )


def _export(p: Parser) -> None:
    """The options of ``robomodel export``."""
    robot_args(p)
    p.add_argument(
        "--lang",
        required=True,
        choices=choices("export", "--lang"),
        help="the language of the code (casadi: a Python module of CasADi functions)",
    )
    p.add_argument(
        "--out",
        required=True,
        metavar="DIR",
        help="the folder to write (new, empty, or an earlier export)",
    )
    p.add_argument(
        "--name",
        metavar="NAME",
        help="the identifier that prefixes the code (default: the robot's name made one, e.g. mp5)",
    )


def _derive(p: Parser) -> None:
    """The options of ``robomodel derive``."""
    robot_args(p, symbolic=True)
    p.add_argument(
        "--format",
        choices=choices("derive", "--format"),
        default="text",
        help="output format (default: text)",
    )
    p.add_argument(
        "--forces",
        metavar="Q1,...,Qn",
        help="constant generalized forces for the closed forms, N·m | N (default: the symbols "
        "Q1..Qn)",
    )
    p.add_argument("--out", metavar="FILE", help="write to this file (default: the terminal)")


def _fk(p: Parser) -> None:
    """The options of ``robomodel fk``."""
    robot_args(p)
    p.add_argument("--q", required=True, metavar="Q1,...,Qn", help="joint values, rad | m")
    json_arg(p, "a table")


def _dynamics(p: Parser) -> None:
    """The options of ``robomodel dynamics``."""
    robot_args(p)
    state_args(p, "rad/s² | m/s²: gives tau (default: none)")
    p.add_argument(
        "--tau",
        metavar="Q1,...,Qn",
        help="generalized forces, N·m | N: gives qdd (default: none)",
    )
    p.add_argument(
        "--friction",
        choices=choices("dynamics", "--friction"),
        default="on",
        help="the joints' friction F(qd) in h, tau and qdd, and on its own line (on, the "
        "default); off: the rigid bodies alone, as Pinocchio's rnea gives them",
    )
    p.add_argument(
        "--derivatives",
        action="store_true",
        help="also the exact derivatives dtau_dq, dtau_dqd, dqdd_dq, dqdd_dqd, dqdd_dtau "
        "(row i: output i, column j: input j) at the state; a build of their own, once",
    )
    json_arg(p, "text")


def _regressor(p: Parser) -> None:
    """The options of ``robomodel regressor``."""
    robot_args(p)
    state_args(p, "rad/s² | m/s² (default: zero)")
    json_arg(p, "text")


MODEL_VERBS: dict[str, Verb] = {
    "catalog": Verb(
        "list the built-in robots",
        "List the built-in robots.",
        _catalog,
    ),
    "cache": Verb(
        "list (or --clear) the compiled models on disk",
        "List the compiled kernels in the cache folder (ROBOMODEL_CACHE_DIR, default the user "
        "cache), or delete them with --clear.",
        _cache,
    ),
    "import": Verb(
        "write a URDF or MJCF arm as a robot file (TOML) a person can read and edit",
        "Read the chain --base .. --tip of a URDF or MJCF (MuJoCo) file and write it as a "
        "robomodel robot file: joint transforms as factors, names kept, numbers as the file "
        "gives them (MJCF: as MuJoCo's compiler computes them).",
        _import,
    ),
    "export-urdf": Verb(
        "write a robot as URDF (kinematics and inertias, no meshes)",
        "Write the robot as a URDF file that Pinocchio and MuJoCo load with the same dynamics. "
        "Named frames and the tool become fixed links.",
        _export_urdf,
    ),
    "export-mjcf": Verb(
        "write a robot as MJCF for MuJoCo (inertias, armature, damping, friction loss)",
        "Write the robot as an MJCF file that MuJoCo loads with the same M (rotor inertias as "
        "armature), bias, damping, friction loss, ranges and force limits (a motor per joint, "
        "ctrl = Q in N·m | N). Named frames and the tool become sites; no meshes.",
        _export_mjcf,
    ),
    "export": Verb(
        "write the model as standalone code: C, Python (numpy) or Octave/MATLAB",
        "Write controller-ready code of the model that needs nothing of robomodel at run "
        "time: M(q), C(q, qd), g(q), friction, the bias, inverse and forward dynamics, the "
        "tool frame, the Jacobian, the link frames and P(q), in SI units. C: NAME.h, NAME.c "
        "(C99, no allocation, no globals, only libm), example.c and a Makefile; Python: "
        "NAME.py (numpy; one state or a batch); Octave: NAME_<function>.m files.",
        _export,
    ),
    "derive": Verb(
        "derive and print the symbolic model",
        "Derive the model symbolically and print it: transition matrices, M(q), C(q, qd), "
        "g(q), friction, Lagrange's equations and, with --forces, the exact reductions. "
        "Parameters may stay symbolic (--symbolic).",
        _derive,
    ),
    "fk": Verb(
        "forward kinematics at one configuration",
        "The frames A_0i of every link, the named frames, the tool frame and the gripper point "
        "at one configuration q, in the base frame O0 (m).",
        _fk,
    ),
    "dynamics": Verb(
        "M, C, g, h and forward/inverse dynamics at one state",
        "The mass matrix M (kg·m² | kg), Coriolis matrix C, gravity g and bias h = C qd + g + F "
        "(N·m | N) at one state; with --tau the accelerations, with --qdd the forces; with --qd "
        "also jacobian_dot_qd, the tool's acceleration J̇ q̇ at qdd = 0 (m/s², then rad/s²).",
        _dynamics,
    ),
    "regressor": Verb(
        "the dynamics as Y(q, qd, qdd) times the parameters, and the base parameters",
        "The regressor Y (n x p) with tau = Y pi at one state: per link m, mx, my, mz (kg, "
        "kg·m), Ixx, Ixy, Iyy, Ixz, Iyz, Izz (kg·m² about O_i in O_i's axes), then per joint "
        "viscous and Coulomb friction and rotor armature where the file has them; and the base "
        "parameters, the combinations a motion can reveal, with their exact expressions.",
        _regressor,
    ),
}
"""These verbs: their line in ``robomodel --help``, their description, their options."""
