"""What a sweep computes: :class:`SweepSpec`, checked once, and its table of inputs.

A sweep either **simulates** every point under the same forces (expressions or constants,
``--forces``) for ``t_end`` seconds, or **reaches**: at every point the gripper is moved to
each target (``--reach x,y,z``, or ``--targets workspace``: targets drawn from the reachable
workspace) along a planned motion of ``t_end`` seconds, and the drive forces it needs are
measured (:func:`robomodel.studies.reach.reach_forces`). The inputs of a point are the swept
parameters' values and, when reaching, the target; its metrics are listed in
:data:`METRICS`.
"""

from __future__ import annotations

import hashlib
import itertools
import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from robomodel.compiled.model import robot_fingerprint
from robomodel.core.formatting import to_json
from robomodel.description.robot import Robot
from robomodel.description.transforms import DescriptionError
from robomodel.description.validation import RobotFileError, validate_values
from robomodel.description.variants import PAYLOAD, with_payload
from robomodel.studies.sweep.sampling import (
    MAX_POINTS,
    ParameterRange,
    SweepError,
    sample_points,
)

__all__ = [
    "METRICS",
    "MOTIONS",
    "SweepSpec",
    "chunks",
    "inputs_table",
    "metric_columns",
    "targets_of",
]

METRICS = {
    "peak_force": "the largest |Q| of each drive over the samples, N·m | N",
    "rms_force": "each drive's RMS force √(∫Q² dt / T), N·m | N",
    "peak_velocity": "the largest |q̇| of each joint over the samples, rad/s | m/s",
    "within_limits": "reaching: 1 where every drive keeps the robot file's force, velocity "
    "and position limits along the motion, else 0",
    "final_state": "q and q̇ at the end (reaching: the goal configuration), and the tool "
    "point x, y, z there, m",
    "tool_error": "reaching: the distance of the tool point from the target at the goal, m",
    "energy_residual": "simulating: the drives' work less friction's, minus the change of "
    "T + P, at the end, J (zero up to the integration error)",
    "duration": "reaching: the motion's duration, s (with motion='fastest': the time-optimal "
    "one's: the shortest cycle the drives allow, or the given cycle)",
    "quintic_peak_force": "reaching with motion='fastest': the quintic's largest |Q| of each "
    "drive for the same duration, N·m | N (what today's sizing asks of the drives)",
    "status": "how the point ended: completed, a limit, unreachable, error: ...",
}
"""Every metric a sweep can record, with what it means."""

ONLY = {
    "tool_error": "reach",
    "within_limits": "reach",
    "energy_residual": "forces",
    "duration": "reach",
    "quintic_peak_force": "fastest",
}
MOTIONS = ("quintic", "fastest")
"""How a reaching sweep moves: the quintic of duration ``t_end``, or the time-optimal motion
along the joint line (:mod:`robomodel.studies.time_optimal`): within ``cycle`` s on the
least drives, or as fast as the robot file's drives allow."""


def metric_columns(metric: str, n: int) -> list[str]:
    """The result columns of ``metric`` for a robot of ``n`` joints."""
    joints = range(1, n + 1)
    if metric == "peak_force":
        return [f"peak_Q{j}" for j in joints]
    if metric == "quintic_peak_force":
        return [f"quintic_peak_Q{j}" for j in joints]
    if metric == "rms_force":
        return [f"rms_Q{j}" for j in joints]
    if metric == "peak_velocity":
        return [f"peak_qd{j}" for j in joints]
    if metric == "final_state":
        return (
            [f"q{j}_final" for j in joints]
            + [f"qd{j}_final" for j in joints]
            + ["x_final", "y_final", "z_final"]
        )
    if metric == "status":
        return ["status", "message"]
    return [metric]


@dataclass(frozen=True)
class SweepSpec:
    """A sweep, checked.

    Attributes
    ----------
    robot : Robot
        The robot as its file (and ``--set``) gives it.
    ranges : tuple of ParameterRange
        The swept parameters.
    sample : {"grid", "lhs", "random"}
    points : int or None
        Points of ``lhs`` and ``random``.
    seed : int
        Of ``lhs``, ``random`` and the workspace targets.
    forces : tuple of str or None
        Simulating: one expression (or number) per joint, N·m | N.
    targets : tuple of (x, y, z)
        Reaching: targets in ``O_0``, m.
    workspace_targets : int
        Reaching: this many more targets drawn from the reachable workspace at the
        robot file's values.
    t_end : float
        The simulated span, or the duration of each planned motion, s.
    samples : int
        Samples per run (the metrics are taken over them).
    q0, qd0 : tuple of float or None
        The start (default rest at zero), rad | m and rad/s | m/s.
    metrics : tuple of str or None
        From :data:`METRICS`; default every one that applies; ``status`` is always
        recorded.
    rtol, atol : float
        Simulating: the integrator's tolerances, as in ``robomodel simulate``.
    motion : {"quintic", "fastest"}
        Reaching: the quintic of ``t_end`` s, or the time-optimal motion along the joint
        line (:data:`MOTIONS`).
    cycle : float or None
        With ``motion="fastest"``: the cycle time, s; each point then records the least
        drives that make the move within it (beside the quintic's, of the same duration);
        ``None``: the shortest cycle the robot file's drives allow.
    payload_at : (x, y, z) or None
        Where a swept ``payload`` sits in the last link's frame ``O_n``, m; default the tool
        point.
    """

    robot: Robot
    ranges: tuple[ParameterRange, ...]
    sample: str = "grid"
    points: int | None = None
    seed: int = 0
    forces: tuple[str, ...] | None = None
    targets: tuple[tuple[float, float, float], ...] = ()
    workspace_targets: int = 0
    t_end: float = 1.0
    samples: int = 501
    q0: tuple[float, ...] | None = None
    qd0: tuple[float, ...] | None = None
    metrics: tuple[str, ...] | None = None
    rtol: float = 1e-10
    atol: float = 1e-12
    payload_at: tuple[float, float, float] | None = None
    motion: str = "quintic"
    cycle: float | None = None

    def __post_init__(self) -> None:
        names = [r.name for r in self.ranges]
        known = set(self.robot.parameters) | {PAYLOAD}
        for name in names:
            if name not in known:
                from robomodel.description.expressions import did_you_mean

                hint = did_you_mean(name, sorted(known))
                have = ", ".join(sorted(self.robot.parameters)) or "none"
                raise SweepError(
                    f"{self.robot.source} has no parameter '{name}'{hint} "
                    f"(its parameters: {have}; 'payload' adds a mass at the tool point, kg)",
                    argument="ranges",
                    item=name,
                )
        self._check_values()
        reaching = bool(self.targets) or self.workspace_targets > 0
        if (self.forces is None) == (not reaching):
            raise SweepError(
                "give either forces (simulate each point) or targets (reach them)",
                argument="targets",
            )
        if self.forces is not None and len(self.forces) != self.robot.dof:
            raise SweepError(
                f"expected {self.robot.dof} values (one per joint), got {len(self.forces)}",
                argument="forces",
            )
        if self.payload_at is not None and PAYLOAD not in names:
            raise SweepError(
                "needs a swept payload (a range payload=LO:HI:N)", argument="payload_at"
            )
        for r in self.ranges:
            if r.name == PAYLOAD and PAYLOAD not in self.robot.parameters and r.lo < 0:
                raise SweepError(
                    f"a mass must not be negative, got {r.lo:g} kg",
                    argument="ranges",
                    item=PAYLOAD,
                )
        if not (math.isfinite(self.t_end) and self.t_end > 0):
            raise SweepError(
                f"must be a positive time in seconds, got {self.t_end}", argument="t_end"
            )
        if not 2 <= self.samples <= 10**6:
            raise SweepError(f"need 2 to 1,000,000 per run, got {self.samples}", argument="samples")
        for name in ("rtol", "atol"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise SweepError(f"must be a positive number, got {value}", argument=name)
        for name in ("q0", "qd0"):
            value = getattr(self, name)
            if value is not None and len(value) != self.robot.dof:
                raise SweepError(
                    f"expected {self.robot.dof} values (one per joint), got {len(value)}",
                    argument=name,
                )
        if self.workspace_targets < 0:
            raise SweepError("must not be negative", argument="workspace_targets")
        if self.sample != "grid" and not self.ranges:
            raise SweepError(
                "needs a parameter to sample (a range)", argument="sample", item=self.sample
            )
        self._check_motion()
        kinds = {self.mode, *(("fastest",) if self.motion == "fastest" else ())}
        if self.metrics is None:
            chosen = tuple(m for m in METRICS if ONLY.get(m, self.mode) in kinds)
            object.__setattr__(self, "metrics", chosen)
        for metric in self.metrics:
            if metric not in METRICS:
                from robomodel.description.expressions import did_you_mean

                hint = did_you_mean(metric, list(METRICS))
                raise SweepError(
                    f"no metric '{metric}'{hint} (there are: {', '.join(METRICS)})",
                    argument="metrics",
                )
            if ONLY.get(metric, self.mode) not in kinds:
                what = {
                    "reach": "targets to reach",
                    "forces": "forces to simulate under",
                    "fastest": "the fastest motion (motion='fastest')",
                }[ONLY[metric]]
                raise SweepError(f"needs {what}", argument="metrics", item=metric)
        if "status" not in self.metrics:
            object.__setattr__(self, "metrics", (*self.metrics, "status"))
        values = sample_points(self.ranges, self.sample, points=self.points, seed=self.seed)
        targets = len(self.targets) + self.workspace_targets if self.mode == "reach" else 1
        if len(values) * targets > MAX_POINTS:
            raise SweepError(
                f"the sweep has {len(values):,} parameter points x {targets:,} targets, more "
                f"than {MAX_POINTS:,} points"
            )

    def _check_motion(self) -> None:
        if self.motion not in MOTIONS:
            raise SweepError(
                f"must be one of {', '.join(MOTIONS)}, got {self.motion!r}", argument="motion"
            )
        if self.motion == "fastest" and self.mode != "reach":
            raise SweepError("the fastest motion needs targets to reach", argument="motion")
        if self.cycle is not None:
            if self.motion != "fastest":
                raise SweepError("a cycle time goes with motion='fastest'", argument="cycle")
            if not (math.isfinite(self.cycle) and 0.01 <= self.cycle <= 10_000):
                raise SweepError(f"seconds in [0.01, 10000], got {self.cycle}", argument="cycle")

    def _check_values(self) -> None:
        """The robot file's checks (masses not negative, inertias physical, ...) at the
        corners of the swept box (at each range's ends where there are many parameters),
        as ``--set`` applies them to one value."""
        ranges = [r for r in self.ranges if r.name in self.robot.parameters]
        if len(ranges) <= 6:
            corners = [
                dict(zip([r.name for r in ranges], c, strict=True))
                for c in itertools.product(*[(r.lo, r.hi) for r in ranges])
            ]
        else:
            corners = [{r.name: v} for r in ranges for v in (r.lo, r.hi)]
        for values in corners:
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")  # the file's own warnings were given
                    validate_values(self.robot.with_parameters(values=values))
            except (RobotFileError, DescriptionError) as exc:
                at = ", ".join(f"{k} = {v:g}" for k, v in values.items())
                reason = str(exc).splitlines()[0]
                raise SweepError(f"at {at}: {reason}", argument="ranges") from None

    @property
    def mode(self) -> str:
        """``"forces"`` (simulate each point) or ``"reach"``."""
        return "forces" if self.forces is not None else "reach"

    @property
    def names(self) -> tuple[str, ...]:
        """The swept parameters, in column order."""
        return tuple(r.name for r in self.ranges)

    def template(self) -> Robot:
        """The robot whose compiled model the sweep runs: ``payload`` added where swept."""
        if PAYLOAD in self.names and PAYLOAD not in self.robot.parameters:
            return with_payload(self.robot, 0.0, at=self.payload_at)
        return self.robot

    @cached_property
    def model_key(self) -> str:
        """The text that identifies the sweep's compiled model: the robot's fingerprint with
        the swept parameters left symbolic, and their names (computed once: every chunk a
        worker runs looks its model up by it)."""
        template = self.template().with_parameters(symbolic=self.names)
        return robot_fingerprint(template.resolved()) + f"\nrun-time parameters {list(self.names)}"

    def parameter_values(self) -> np.ndarray:
        """The sampled parameter values, ``(K, len(names))``."""
        return sample_points(self.ranges, self.sample, points=self.points, seed=self.seed)

    def columns(self) -> list[str]:
        """Every result column: the point, its inputs, then its metrics."""
        inputs = ["point", *self.names] + (["x", "y", "z"] if self.mode == "reach" else [])
        metrics = [c for m in self.metrics for c in metric_columns(m, self.robot.dof)]
        return inputs + metrics

    def describe(self) -> dict:
        """The sweep as JSON-ready data (``sweep.json``)."""
        return {
            "robot": self.robot.name,
            "source": str(self.robot.source),
            "mode": self.mode,
            "parameters": [
                {"name": r.name, "lo": r.lo, "hi": r.hi, "count": r.count} for r in self.ranges
            ],
            "sample": self.sample,
            "points": self.points,
            "seed": self.seed,
            "forces": list(self.forces) if self.forces is not None else None,
            "targets": [list(t) for t in self.targets],
            "workspace_targets": self.workspace_targets,
            "t_end": self.t_end,
            "samples": self.samples,
            "q0": list(self.q0) if self.q0 is not None else None,
            "qd0": list(self.qd0) if self.qd0 is not None else None,
            "metrics": list(self.metrics),
            "payload_at": list(self.payload_at) if self.payload_at is not None else None,
            "rtol": self.rtol if self.mode == "forces" else None,
            "atol": self.atol if self.mode == "forces" else None,
            "motion": self.motion,
            "cycle": self.cycle,
        }

    def key(self, *texts: str) -> str:
        """A hash of the sweep, of everything in the robot that a point's result depends on
        (its model with the swept parameters left symbolic, its numbers at the file's values,
        where the workspace targets are drawn, and its joint limits, which stop runs), of
        robomodel's version and source, and of ``texts`` (the inputs): the same exactly when
        the same points would give the same results, what a restarted sweep checks before it
        keeps the points already done."""
        from robomodel.compiled import kernel_cache
        from robomodel.core.version import __version__

        template = self.template()
        limits = [link.limits for link in template.links]
        parts = [
            to_json(self.describe()),
            self.model_key,
            robot_fingerprint(template.resolved()),
            repr(limits),
            __version__,
            kernel_cache.source_digest(),
            *texts,
        ]
        return hashlib.sha256("\n".join(parts).encode()).hexdigest()[:20]


def targets_of(spec: SweepSpec, workspace_points: np.ndarray | None) -> np.ndarray:
    """The reach targets, ``(T, 3)`` m: those given, then the workspace's."""
    given = np.array(spec.targets, dtype=float).reshape(-1, 3)
    if workspace_points is None:
        return given
    return np.vstack([given, np.asarray(workspace_points, dtype=float).reshape(-1, 3)])


def inputs_table(spec: SweepSpec, targets: np.ndarray | None) -> dict[str, np.ndarray]:
    """Every point's inputs: ``point`` (0, 1, ...), the parameters, and when reaching the
    target ``x, y, z`` (every parameter point with every target, parameters outermost)."""
    values = spec.parameter_values()
    if spec.mode == "reach":
        t = np.asarray(targets, dtype=float).reshape(-1, 3)
        values = np.repeat(values, len(t), axis=0)
        t = np.tile(t, (len(values) // max(len(t), 1), 1))
    table: dict[str, np.ndarray] = {"point": np.arange(len(values))}
    for k, name in enumerate(spec.names):
        table[name] = values[:, k]
    if spec.mode == "reach":
        table |= {"x": t[:, 0], "y": t[:, 1], "z": t[:, 2]}
    return table


def chunks(count: int, size: int) -> Sequence[range]:
    """The points ``0..count-1`` in consecutive chunks of ``size`` (the last shorter)."""
    return [range(i, min(i + size, count)) for i in range(0, count, size)]
