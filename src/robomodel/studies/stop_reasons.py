"""Why a run stopped, for people: which joint, when, and why where the integrator cannot
know (an overflow it saw as a failed factorization of M, a step budget spent following a
sticking joint, a stiff motion or one too fast), from the raw result of either integrator
and the run's settings (:func:`~robomodel.studies.simulation.trajectory_from_raw`)."""

from __future__ import annotations

import numpy as np

from robomodel.compiled.integrator import Status
from robomodel.compiled.model import CompiledModel

__all__ = ["budget_reason", "stop_message"]

# s: a step at least this long is one a robot's smooth motion takes (10²–10⁴ steps per
# simulated second at the default tolerances): a budget spent on such steps was short for
# the span, not spent on a motion the steps cannot follow.
_ORDINARY_STEP = 1e-4
# Beyond this the product of two such numbers overflows double precision (1.8e308), as
# M's factorization, the velocity terms (q̇²) and the articulated inertias compute them.
_BIG = 1e150


def _num(x: float) -> str:
    """``x`` to 3 digits as people write it: 1e12, 3.2e-7, 0.25 (not 1e+12, 3.2e-07)."""
    text = f"{x:.3g}"
    mantissa, _, exponent = text.partition("e")
    return f"{mantissa}e{int(exponent)}" if exponent else text


def stop_message(
    model: CompiledModel, raw: dict, status: Status, settings: dict, arrays: tuple[np.ndarray, ...]
) -> tuple[Status, str]:
    """What stopped the run, for people (to which joint, when, and why where the
    integrator cannot know: an overflow it saw as a failed factorization of M), and the
    status it amounts to.

    Parameters
    ----------
    model
        The model that ran.
    raw
        The integrator's raw result (``t_stop``, ``joint``, ``value``, ``bound``,
        ``message``, and the step counts and last step for a spent budget).
    status
        The status the integrator returned.
    settings
        The run's settings (``t_span``, ``max_steps``, ``dt``, ``decimated``).
    arrays
        ``(q, qd, qdd, tau)``, the samples kept.

    Returns
    -------
    tuple of (Status, str)
        The status (an overflow seen as a singular mass matrix told as one) and the message.
    """
    robot = model.robot
    t = raw["t_stop"]
    j = raw["joint"]
    joint = robot.joints[j] if 0 <= j < robot.dof else None
    name = joint.name if joint else "the state"
    unit = joint.unit if joint else ""
    value, bound = raw["value"], raw["bound"]
    at = f"stopped at t = {t:.6g} s"
    if status == Status.COMPLETED:
        tail = f"; {settings['decimated']}" if settings.get("decimated") else ""
        return status, f"completed at t = {t:.6g} s{tail}"
    if status in (Status.LOWER_LIMIT, Status.UPPER_LIMIT):
        side = "below its lower" if status == Status.LOWER_LIMIT else "above its upper"
        return status, (f"{at}: {name} = {value:.6g} {unit} went {side} limit {bound:.6g} {unit}")
    if status == Status.VELOCITY_LIMIT:
        return status, (
            f"{at}: the speed of {name}, {abs(value):.6g} {unit}/s, exceeds its "
            f"velocity limit {bound:.6g} {unit}/s"
        )
    if status == Status.FORCE_LIMIT:
        fu = joint.force_unit if joint else ""
        return status, (
            f"{at}: the drive of {name} would need {abs(value):.6g} {fu}, beyond "
            f"its force limit {bound:.6g} {fu}"
        )
    if status == Status.FORCE_ERROR:
        return status, f"{at}: the forces could not be evaluated: {raw['message']}"
    if status == Status.INTERRUPTED:
        return status, f"interrupted at t = {t:.6g} s"
    if status == Status.STEP_BUDGET:
        return status, f"{at}: {budget_reason(model, raw, settings, arrays)}"
    if status in (Status.NON_FINITE_STATE, Status.SINGULAR_MASS_MATRIX, Status.STEP_SIZE_TOO_SMALL):
        overflow = _overflow(model, arrays)
        if overflow:
            return Status.NON_FINITE_STATE, f"{at}: {overflow}"
    if status == Status.NON_FINITE_STATE:
        return status, f"{at}: {_non_finite(model, arrays, name, value)}"
    if status == Status.SINGULAR_MASS_MATRIX:
        return status, f"{at}: {_not_positive_definite(model, arrays)}"
    if status == Status.STEP_SIZE_TOO_SMALL:
        pace = _pace(model, arrays)
        pace = f": {pace} (too fast for double precision," if pace else " ("
        return status, (
            f"{at}: the step size fell below the floating-point resolution"
            f"{pace} a singularity or a discontinuous force?)"
        )
    return status, f"{at}: {status.text}"


def _last_finite(arrays: tuple[np.ndarray, ...]) -> tuple[np.ndarray, ...] | None:
    """``(q, qd, qdd, tau)`` of the last sample whose state is finite (None: no such)."""
    q, qd = arrays[0], arrays[1]
    ok = np.flatnonzero(np.all(np.isfinite(q), axis=1) & np.all(np.isfinite(qd), axis=1))
    return None if ok.size == 0 else tuple(a[ok[-1]] for a in arrays)


def _overflow(model: CompiledModel, arrays: tuple[np.ndarray, ...]) -> str | None:
    """Why the last finite state is at the end of double precision, where it is: entries of
    M, a position, a velocity or an acceleration beyond 1e150 (their products overflow),
    or velocity terms that overflow; None where nothing is that large."""
    last = _last_finite(arrays)
    if last is None:
        return None
    q, qd, qdd, tau = last
    joints = model.robot.joints
    with np.errstate(all="ignore"):
        M = np.asarray(model.mass_matrix(q), dtype=float)
        h = np.asarray(model.bias(q, qd), dtype=float)
    big = np.where(np.isfinite(M), np.abs(M), np.inf)
    if np.max(big) > _BIG:
        i, k = np.unravel_index(int(np.argmax(big)), M.shape)
        metres = {"revolute": 1, "prismatic": 0}
        power = metres[joints[i].kind] + metres[joints[k].kind]
        unit = "kg" + ("", "·m", "·m²")[power]
        return (
            f"the state overflowed: M(q) has entries of {_num(big[i, k])} {unit}, beyond "
            f"1e150, and the computation overflows double precision (1.8e308): masses "
            f"or inertias too large for it"
        )
    if not _positive_definite(M):
        return None  # a mass matrix that is not positive definite, not an overflow
    for values, what, per in ((qd, "velocity", "/s"), (q, "position", "")):
        k = int(np.argmax(np.abs(values)))
        if abs(values[k]) > _BIG:
            return (
                f"the {what} of {joints[k].name} reached {_num(values[k])} "
                f"{joints[k].unit}{per}: the state overflowed"
            )
    if not np.all(np.isfinite(h)):
        k = int(np.argmax(np.abs(qd)))
        return (
            f"the velocity terms C(q, q̇) q̇ overflow at the velocity "
            f"{_num(qd[k])} {joints[k].unit}/s of {joints[k].name}: the state "
            "overflowed"
        )
    a = np.where(np.isfinite(qdd), np.abs(qdd), np.inf)
    k = int(np.argmax(a))
    if a[k] > _BIG:
        return (
            f"the acceleration of {joints[k].name} reached {_num(qdd[k])} "
            f"{joints[k].unit}/s²{_under(model, tau)}: the state overflowed"
        )
    return None


def _non_finite(
    model: CompiledModel, arrays: tuple[np.ndarray, ...], name: str, value: float
) -> str:
    """The state became non-finite within a step from a state not yet extreme: what grew
    fastest there."""
    pace = _pace(model, arrays)
    if not pace:
        return f"the state of {name} became non-finite ({value})"
    return f"the state overflowed within the next step: there {pace}"


def _pace(model: CompiledModel, arrays: tuple[np.ndarray, ...]) -> str:
    """``q2 moves at 1e122 rad/s and q1 accelerates at 3e133 rad/s²``: the fastest joints at
    the last finite state ("" where there is none)."""
    last = _last_finite(arrays)
    if last is None:
        return ""
    _, qd, qdd, _ = last
    joints = model.robot.joints
    v = int(np.argmax(np.abs(qd)))
    a = int(np.argmax(np.where(np.isfinite(qdd), np.abs(qdd), np.inf)))
    return (
        f"{joints[v].name} moves at {_num(qd[v])} {joints[v].unit}/s and {joints[a].name} "
        f"accelerates at {_num(qdd[a])} {joints[a].unit}/s²"
    )


def _positive_definite(M: np.ndarray) -> bool:
    try:
        np.linalg.cholesky(M)
    except np.linalg.LinAlgError:
        return False
    return True


def _under(model: CompiledModel, tau: np.ndarray) -> str:
    """`` under forces up to 1e12 N·m`` (the largest applied), or nothing if unknown."""
    if tau.size == 0 or not np.all(np.isfinite(tau)):
        return ""
    k = int(np.argmax(np.abs(tau)))
    return f" under forces up to {_num(abs(tau[k]))} {model.robot.joints[k].force_unit}"


def _not_positive_definite(model: CompiledModel, arrays: tuple[np.ndarray, ...]) -> str:
    """The mass matrix is not positive definite: at the last state, or just after it."""
    last = _last_finite(arrays)
    if last is not None:
        q = last[0]
        M = np.asarray(model.mass_matrix(q), dtype=float)
        if np.all(np.isfinite(M)) and not _positive_definite(M):
            smallest = float(np.min(np.linalg.eigvalsh((M + M.T) / 2)))
            where = ", ".join(
                f"{j.name} = {v:.6g}" for j, v in zip(model.robot.joints, q, strict=True)
            )
            return (
                f"the mass matrix is not positive definite at {where} (its smallest "
                f"eigenvalue is {_num(smallest)}): a link without mass or "
                "inertia?"
            )
    return (
        "the mass matrix is no longer positive definite at a state the integrator tried "
        "just after this"
    )


def budget_reason(
    model: CompiledModel, raw: dict, settings: dict, arrays: tuple[np.ndarray, ...]
) -> str:
    """What the steps were following when the step budget ran out: a joint that sticks, a
    stiff motion (Hairer's test), or a motion too fast for them.

    Parameters
    ----------
    model, raw, settings, arrays
        As in :func:`stop_message`.

    Returns
    -------
    str
        The sentence, starting with the budget and the steps tried.
    """
    t, t_end = raw["t_stop"], settings["t_span"][1]
    h = float(raw.get("h", 0.0))
    tried = int(raw["steps"]) + int(raw["rejected"])
    head = f"the step budget of {settings['max_steps']:,} steps ran out ({tried:,} tried)"
    if settings.get("dt"):
        return f"{head}, {t_end - t:.6g} s before the end (raise max_steps or a coarser dt)"
    if h >= _ORDINARY_STEP:
        # a step a smooth motion takes: the span is long for its budget, nothing is wrong
        more = (t_end - t) / h
        return (
            f"{head} at t = {t:.6g} s with ordinary steps of {_num(h)} s: the span needs "
            f"about {_num(tried + more)} steps in all; raise max_steps to that (or a "
            "shorter span, coarser tolerances)"
        )
    if h > 0:
        head += (
            f": the step size fell to {_num(h)} s, so the remaining {_num(t_end - t)} s "
            f"would take some {_num((t_end - t) / h)} more steps"
        )
    last = _last_finite(arrays)
    if last is None:
        return head
    q, qd, qdd, tau = last
    joints = model.robot.joints
    stuck = _sticking(model, q, qd, tau)
    if stuck is not None:
        j, c = stuck
        return (
            f"{head}: {joints[j].name} sticks: its velocity {_num(qd[j])} "
            f"{joints[j].unit}/s chatters about zero where Coulomb friction "
            f"({c:g} {joints[j].force_unit}) holds it, and the adaptive steps follow the "
            "chatter of sign(q̇); a fixed step (dt) passes through it"
        )
    # Hairer's estimate of the equations' fastest rate |λ| along the step (1/s), against
    # the fastest turning joint's (rad/s): the rate at which the trigonometry changes.
    rate = float(raw.get("hlamb", 0.0)) / h if h > 0 else 0.0
    turning = [abs(v) for v, j in zip(qd, joints, strict=True) if j.kind == "revolute"]
    if rate > 0 and (raw.get("stiff") or rate > 100 * max(1.0, *turning)):
        what = (
            "the motion is stiff: DOP853's steps are held at its stability limit by"
            if raw.get("stiff")
            else "the steps resolve a fast mode of the equations,"
        )
        return (
            f"{head}: {what} an eigenvalue of about {_num(rate)} 1/s (a time constant of "
            f"{_num(1 / rate)} s: a high-gain controller, stiff coupling or very light "
            f"links?); a fixed step dt below {_num(2.5 / rate)} s passes through "
            "it, the implicit method radau steps over it"
        )
    with np.errstate(all="ignore"):
        a = np.where(np.isfinite(qdd), np.abs(qdd), np.inf)
    k = int(np.argmax(a))
    return (
        f"{head}: the motion is too fast to follow:{_under(model, tau)}, "
        f"{joints[k].name} accelerates at {_num(qdd[k])} {joints[k].unit}/s² and moves at "
        f"{_num(qd[k])} {joints[k].unit}/s"
    )


def _sticking(
    model: CompiledModel, q: np.ndarray, qd: np.ndarray, tau: np.ndarray
) -> tuple[int, float] | None:
    """``(joint, its Coulomb friction)`` of a joint at rest that its Coulomb friction holds:
    moving either way, friction would turn it back (Filippov's sliding condition,
    ``q̈_j < 0`` just above ``q̇_j = 0`` and ``> 0`` just below). None where none."""
    coulomb = [float(j.coulomb) for j in model.robot.joints]
    for j, c in enumerate(coulomb):
        if c == 0 or not abs(qd[j]) < 1e-6 or not np.all(np.isfinite(tau)):
            continue
        side = []
        for direction in (1e-300, -1e-300):  # sign(q̇_j) = ±1, the viscous part nothing
            v = np.array(qd, dtype=float)
            v[j] = direction
            try:
                side.append(float(model.forward_dynamics(q, v, tau)[j]))
            except ValueError:  # M not positive definite: no verdict
                return None
        if side[0] < 0 < side[1]:
            return j, c
    return None
