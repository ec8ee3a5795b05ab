"""What the verbs' parsers share: the closed sets of values an option takes (from the
library that defines them), the robot and simulation options, progress bars."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import dataclass

__all__ = [
    "CHOICES",
    "CONTROLLERS",
    "FRICTION_MODES",
    "SWEEP_TARGETS",
    "Parser",
    "Verb",
    "choices",
    "json_arg",
    "progress_args",
    "robot_args",
    "simulation_args",
    "state_args",
    "tolerance_args",
]

SWEEP_TARGETS = ("workspace",)
"""``sweep --targets``: where targets come from (drawn from the reachable workspace)."""

FRICTION_MODES = ("on", "off")
"""``dynamics --friction``: the joints' friction in h, tau and qdd, or the rigid bodies alone."""

CONTROLLERS = ("none", "pd")
"""``analytic --controller``: the open loop, or a PD law (its gains ``--kp``, ``--kd``)."""

CHOICES = {
    ("export", "--lang"): ("robomodel.export", "LANGUAGES"),
    ("derive", "--format"): ("robomodel.symbolic.printing", "FORMATS"),
    ("identify", "--method"): ("robomodel.studies.identification.estimation", "METHODS"),
    ("simulate", "--method"): ("robomodel.studies.state_jacobian", "METHODS"),
    ("reach", "--method"): ("robomodel.studies.reach", "METHODS"),
    ("reach", "--profile"): ("robomodel.studies.reach", "PROFILES"),
    ("reach", "--control"): ("robomodel.studies.reach", "CONTROLS"),
    ("reach", "--path"): ("robomodel.studies.reach", "PATHS"),
    ("sizing", "--motion"): ("robomodel.studies.sweep.spec", "MOTIONS"),
    ("reach", "--redundancy"): ("robomodel.studies.redundancy", "RULES"),
    ("sweep", "--sample"): ("robomodel.studies.sweep.sampling", "METHODS"),
    ("sweep", "--targets"): ("robomodel.cli.options", "SWEEP_TARGETS"),
    ("analytic", "--controller"): ("robomodel.cli.options", "CONTROLLERS"),
    ("dynamics", "--friction"): ("robomodel.cli.options", "FRICTION_MODES"),
}
"""(verb, option) → (module, constant): where each closed set of values is defined."""


def choices(verb: str, option: str) -> list[str]:
    """The values ``verb``'s ``option`` accepts: the library constant :data:`CHOICES` names."""
    from importlib import import_module

    module, name = CHOICES[verb, option]
    return list(getattr(import_module(module), name))


Parser = argparse.ArgumentParser


@dataclass(frozen=True)
class Verb:
    """One verb of the command line.

    Attributes
    ----------
    summary : str
        Its line in ``robomodel --help``.
    description : str
        The paragraph of ``robomodel VERB --help``.
    options : callable
        ``options(parser)`` adds its arguments (and imports what their choices need).
    """

    summary: str
    description: str
    options: Callable[[Parser], None]


def robot_args(p: Parser, *, symbolic: bool = False) -> None:
    p.add_argument(
        "robot",
        help="catalog name (e.g. mp5), or a robot file: TOML, URDF (.urdf) or MJCF (MuJoCo .xml)",
    )
    if symbolic:
        p.add_argument(
            "--symbolic",
            metavar="NAMES",
            help="parameters to keep symbolic, e.g. a2,m5 (or 'all'); default none",
        )
    p.add_argument(
        "--set",
        action="append",
        metavar="NAME=VALUE",
        help="set parameters, e.g. a2=0.25,m5=10, SI units; repeatable",
    )
    p.add_argument(
        "--base",
        metavar="LINK",
        help="URDF/MJCF: the link (body) the chain starts at (default: the root, MJCF's world)",
    )
    p.add_argument(
        "--tip",
        metavar="LINK",
        help="URDF/MJCF: the link (body) the chain ends at (default: the tip of the only chain)",
    )


def state_args(p: Parser, qdd: str) -> None:
    p.add_argument("--q", required=True, metavar="Q1,...,Qn", help="joint values, rad | m")
    p.add_argument(
        "--qd", metavar="QD1,...,QDn", help="joint velocities, rad/s | m/s (default: zero)"
    )
    p.add_argument("--qdd", metavar="QDD1,...,QDDn", help=f"joint accelerations, {qdd}")


def json_arg(p: Parser, default: str) -> None:
    p.add_argument("--json", action="store_true", help=f"print JSON (default: {default})")


def progress_args(p: Parser) -> None:
    bar = p.add_mutually_exclusive_group()
    bar.add_argument(
        "--progress",
        dest="progress",
        action="store_true",
        default=None,
        help="show a progress bar (default: on a terminal)",
    )
    bar.add_argument(
        "--no-progress", dest="progress", action="store_false", help="never show a progress bar"
    )


def tolerance_args(p: Parser) -> None:
    p.add_argument(
        "--rtol",
        type=float,
        default=1e-10,
        help="relative tolerance of the integrator (default: 1e-10)",
    )
    p.add_argument(
        "--atol",
        type=float,
        default=1e-12,
        help="absolute tolerance of the integrator (default: 1e-12)",
    )


def simulation_args(p: Parser) -> None:
    p.add_argument(
        "--q0", metavar="Q1,...,Qn", help="initial joint values, rad | m (default: zero)"
    )
    p.add_argument(
        "--qd0",
        metavar="QD1,...,QDn",
        help="initial joint velocities, rad/s | m/s (default: zero)",
    )
    tolerance_args(p)
    p.add_argument(
        "--samples",
        type=int,
        metavar="N",
        help="output samples over the run (default: 1001; run: 2001)",
    )
    progress_args(p)
