"""The Python engine of :func:`robomodel.studies.simulation.simulate`: the compiled
integrator's algorithm with scipy's ``DOP853`` stepped by hand (or classical RK4 with the
forces held over each step) and Python callbacks; also the implicit ``Radau`` (IIA, order 5)
with the exact Jacobian of the state derivative (:mod:`robomodel.studies.state_jacobian`),
stepped and guarded the same way, for stiff motions.

It runs where a model has no compiled integrator (the Python backend, no C compiler) or when
``engine="python"`` is asked for, and behaves as the C one: the same guardrails, the same
location of a violation inside a step (a scan, then bisection on the dense output), the same
shrinking of the step to close in on a failing force, the same step budget, stiffness test
and sampling of a fixed step, and the same raw result (a dict with ``t``, ``y``, ``Q``,
``qdd``, ``status`` (a :class:`~robomodel.compiled.integrator.Status`), ``t_stop``,
``steps``, ``rejected``, ``nfev``, ``joint``, ``value``, ``bound``, ``message``, ``h`` (the
last step, s), ``hlamb`` and ``stiff`` (Hairer's stiffness test), ``every``).
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from robomodel.compiled.integrator import Status
from robomodel.studies.state_jacobian import velocity_tolerances

__all__ = ["integrate_python"]


def integrate_python(
    model,
    force,
    y0,
    times,
    t_end,
    rtol,
    atol,
    max_step,
    dt,
    every,
    limits,
    bar,
    max_steps: int = 0,
    coulomb=None,
    jacobian=None,
) -> dict:
    """The integrator of the compiled model, with scipy's DOP853 and Python callbacks.

    Parameters
    ----------
    model
        A compiled model (its ``forward_dynamics``, ``n``, and ``friction`` where ``y0``
        carries the work of friction).
    force
        ``Q(t, q, qd)``; an exception or a non-finite value stops the run (force error).
    y0 : ndarray, shape (2n + 1,) or (2n + 2,)
        ``q``, ``qd``, the drives' work and, with a last entry, the work of friction
        ``∫ q̇·F(q̇) dt`` (``model.friction``) at ``times[0]``.
    times : ndarray
        Output times, ``times[0]`` the start.
    t_end, rtol, atol, max_step, dt, every
        As in :func:`~robomodel.studies.simulation.simulate` (``dt`` None or 0: DOP853).
    limits : tuple of ndarray
        ``(lower, upper, velocity, force_limit)`` per joint (inf where none).
    bar : callable
        Called with the time after each step (progress).
    max_steps
        The step budget: steps tried (accepted or rejected) before the run stops with
        :attr:`Status.STEP_BUDGET`; 0: none.
    coulomb : ndarray, shape (n,), optional
        The joints' Coulomb friction (N·m | N): the adaptive steps follow its stick and slip
        as the compiled integrator does (a slipping joint's friction ``coulomb·slip`` held
        over the step, a stuck one at ``q̇ = 0`` while its friction can hold it, the changes
        located between steps). None: ``sign(q̇)`` as the model gives it.
    jacobian : callable, optional
        The adaptive steps are Radau's instead of DOP853's, with this Jacobian of the state
        derivative: ``jacobian(t, q, qd, Q, applied, friction)`` (a
        :class:`~robomodel.studies.state_jacobian.StateJacobian`). Where a joint sticks (its
        mode's dynamics hold it) the Jacobian is central differences of the right-hand side.

    Returns
    -------
    dict
        The raw result, as the compiled integrator returns it (see the module notes).
    """
    # Friction modes are followed by the adaptive steps only; RK4 holds sign(q̇) as given.
    run = _Run(model, force, y0, float(times[0]), limits, None if dt else coulomb)
    run.jacobian = jacobian
    status = Status.COMPLETED
    try:
        tau = run.start()
        status = run.check_state(run.y, tau)
        if status == Status.COMPLETED and dt:
            status = run.fixed_steps(tau, t_end, dt, every, max_steps, bar)
        elif status == Status.COMPLETED:
            tolerances = {"rtol": rtol, "atol": atol, "max_step": max_step}
            status = run.adaptive_steps(times, t_end, tolerances, max_steps, bar)
    except _ForceFailure as exc:
        status, run.info["message"] = Status.FORCE_ERROR, str(exc)
    except _Singular as exc:
        status = Status.NON_FINITE_STATE if exc.overflowed else Status.SINGULAR_MASS_MATRIX
    except KeyboardInterrupt:
        status = Status.INTERRUPTED
    if status:
        run.keep_the_stop()
    return run.result(status, every)


class _StepEnd(NamedTuple):
    """Where an accepted adaptive step ends, once its violations are located."""

    t_sampled: float  # outputs are sampled up to here (the last good instant)
    t: float  # the step ends here: its end, or the first bad instant
    y: np.ndarray  # the state at ``t``
    dense: Callable | None  # the step's dense output, where it was needed
    status: Status
    switching: bool  # the step ends at a change of friction mode


class _Run:
    """The state of one run: the model and force, the friction modes, the current instant
    and state, the counters and the history recorded so far.

    Its methods are the steps of ``integrate_run`` in the compiled integrator
    (``compiled/csrc/runtime_integrator.c``): ``mode_dynamics``, ``mode_event``, ``switch_modes``,
    ``check_state`` (its ``violates``), the fixed RK4 steps and the adaptive DOP853 steps
    with the location of an event on the dense output, and the sampling of the outputs.
    """

    def __init__(self, model, force, y0, t0: float, limits, coulomb) -> None:
        self.model, self.force, self.n = model, force, model.n
        self.width = len(y0)  # 2n + 1, or 2n + 2 with the work of friction
        self.limits = limits  # (lower, upper, velocity, force_limit) per joint
        # The friction modes (None: none): +1 or -1 slipping that way, 0 stuck.
        self.slip = None
        if coulomb is not None:
            self.coulomb = np.maximum(np.asarray(coulomb, dtype=float), 0.0)
            self.slip = np.sign(np.asarray(y0, dtype=float)[self.n : 2 * self.n])
        self.switches = 0
        self.t, self.y = t0, np.array(y0, dtype=float)
        self.steps = self.retried = self.nfev = 0
        self.next_output = 1  # the index in ``times`` of the next output to sample
        self.out_t, self.out_y, self.out_q, self.out_a = [], [], [], []
        self.info = {"joint": -1, "value": 0.0, "bound": 0.0, "message": ""}
        # The last step and Hairer's stiffness test, as the compiled integrator keeps them.
        self.stiffness = {"h": 0.0, "hlamb": 0.0, "iasti": 0, "nonsti": 0, "stiff": 0}
        self.jacobian = None  # Radau's steps with this Jacobian; None: DOP853's
        self.njev = 0
        self.velocity_atol = self.velocity_most = None  # Radau's velocity tolerances
        self.newton_window = (0, 0)  # steps and Jacobians at the start of the last 16 steps

    # -- the right-hand side ----------------------------------------------------------------

    def force_at(self, t: float, y: np.ndarray) -> np.ndarray:
        """The user's force at ``(t, y)``, checked: ``n`` finite numbers."""
        n = self.n
        q, qd = y[:n], y[n : 2 * n]
        try:
            tau = np.asarray(self.force(t, q.copy(), qd.copy()), dtype=float).reshape(-1)
            if tau.size != n:
                raise ValueError(f"the force function returned {tau.size} values, expected {n}")
        except Exception as exc:  # a user's function: report, do not crash
            raise _ForceFailure(f"{type(exc).__name__}: {exc}") from exc
        if not np.all(np.isfinite(tau)):
            k = int(np.argmin(np.isfinite(tau)))
            raise _ForceFailure(f"Q{k + 1} = {tau[k]} at t = {t:.9g} s")
        return tau

    def forward(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """The model's ``q̈``; a mass matrix that is not positive definite is :class:`_Singular`."""
        try:
            return self.model.forward_dynamics(q, qd, tau)
        except ValueError:  # M not positive definite, or a state that overflowed
            overflowed = not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd)))
            raise _Singular(overflowed) from None

    def correction(self, qd: np.ndarray) -> np.ndarray:
        """The mode's Coulomb friction less the model's ``coulomb·sign(q̇)``."""
        return self.coulomb * (self.slip - np.sign(qd))

    def mode_dynamics(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray):
        """``(q̈, hold)`` in the friction modes: ``hold`` the friction each stuck joint
        needs to stay (zero elsewhere), as ``mode_dynamics`` in the compiled integrator."""
        if self.slip is None:
            return self.forward(q, qd, tau), None
        tau = tau - self.correction(qd)
        stuck = (self.coulomb > 0) & (self.slip == 0)
        if not stuck.any():
            return self.forward(q, qd, tau), np.zeros(self.n)
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd))):
            raise _Singular(True)
        M = np.asarray(self.model.mass_matrix(q), dtype=float)
        b = tau - np.asarray(self.model.bias(q, qd), dtype=float)
        free = ~stuck
        qdd = np.zeros(self.n)
        if free.any():
            try:
                factor = np.linalg.cholesky(M[np.ix_(free, free)])
            except np.linalg.LinAlgError:
                raise _Singular() from None
            qdd[free] = np.linalg.solve(factor.T, np.linalg.solve(factor, b[free]))
        return qdd, np.where(stuck, b - M @ qdd, 0.0)

    def accelerations(self, t: float, y: np.ndarray):
        """``(Q, q̈)`` at ``(t, y)`` in the current friction modes."""
        tau = self.force_at(t, y)
        return tau, self.mode_dynamics(y[: self.n], y[self.n : 2 * self.n], tau)[0]

    def works(self, qd: np.ndarray, tau: np.ndarray) -> list[float]:
        """The rates of the drives' work and, where carried, of friction's."""
        if self.width == 2 * self.n + 1:
            return [qd @ tau]
        friction = self.model.friction(qd)
        if self.slip is not None:
            friction = friction + self.correction(qd)
        return [qd @ tau, qd @ friction]

    def rate(self, t: float, y: np.ndarray) -> np.ndarray:
        """The right-hand side of the adaptive steps: ``ẏ`` with the force at ``t``."""
        self.nfev += 1
        tau, qdd = self.accelerations(t, y)
        return np.concatenate(
            [y[self.n : 2 * self.n], qdd, self.works(y[self.n : 2 * self.n], tau)]
        )

    def held_rate(self, y: np.ndarray, held: np.ndarray) -> np.ndarray:
        """The right-hand side of an RK4 step: ``ẏ`` with the force ``held`` over the step."""
        self.nfev += 1
        n = self.n
        qdd = self.forward(y[:n], y[n : 2 * n], held)
        return np.concatenate([y[n : 2 * n], qdd, self.works(y[n : 2 * n], held)])

    def state_jacobian(self, t: float, y: np.ndarray) -> np.ndarray:
        """Radau's ``∂ẏ/∂y`` at ``(t, y)``: exact in the friction modes that slip, central
        differences of :meth:`rate` where a joint sticks (its dynamics are then the free
        joints' alone)."""
        n = self.n
        self.njev += 1
        if self.slip is not None and np.any((self.coulomb > 0) & (self.slip == 0)):
            return self.differenced_jacobian(t, y)
        q, qd = y[:n], y[n : 2 * n]
        tau = self.force_at(t, y)
        applied = tau if self.slip is None else tau - self.correction(qd)
        friction = None
        if self.width == 2 * n + 2:
            friction = self.model.friction(qd)
            if self.slip is not None:
                friction = friction + self.correction(qd)
        try:
            return self.jacobian(t, q.copy(), qd.copy(), tau, applied, friction)
        except ValueError:  # M not positive definite (SingularMassMatrix)
            overflowed = not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd)))
            raise _Singular(overflowed) from None
        except Exception as exc:  # a user's controller's jacobian(): report, do not crash
            raise _ForceFailure(f"the force's Jacobian: {type(exc).__name__}: {exc}") from exc

    def radau_atol(self, rtol: float, atol: float) -> np.ndarray:
        """Radau's absolute tolerances: ``atol`` for the positions, none for the works (see
        :meth:`solver`), the velocities' at least their rounding floor
        (:func:`~robomodel.studies.state_jacobian.velocity_tolerances`, from the Jacobian at
        the start), raised by :meth:`newton_is_noise_bound`; kept in ``velocity_atol``."""
        n = self.n
        if self.velocity_atol is None:
            jac = self.state_jacobian(self.t, self.y)
            self.velocity_atol, self.velocity_most = velocity_tolerances(jac, n, rtol, atol)
        out = np.full(self.width, np.inf)
        out[:n] = atol
        out[n : 2 * n] = self.velocity_atol
        return out

    def newton_is_noise_bound(self) -> bool:
        """Whether Radau's Newton iteration is held by rounding: its Jacobian evaluated again
        (an iteration that did not converge) in half of the last 16 steps. Then the
        velocities' tolerances are raised tenfold, at most to their ceiling, and True."""
        steps, evaluations = self.newton_window
        if self.steps - steps < 16:
            return False
        self.newton_window = (self.steps, self.njev)
        if self.njev - evaluations < 8 or np.all(self.velocity_atol >= self.velocity_most):
            return False
        self.velocity_atol = np.minimum(10 * self.velocity_atol, self.velocity_most)
        return True

    def differenced_jacobian(self, t: float, y: np.ndarray) -> np.ndarray:
        """Central differences of :meth:`rate` in ``q`` and ``q̇`` (the works' columns zero)."""
        jac = np.zeros((self.width, self.width))
        for j in range(2 * self.n):
            h = 6e-6 * max(1.0, abs(y[j]))
            up, down = np.array(y, dtype=float), np.array(y, dtype=float)
            up[j] += h
            down[j] -= h
            jac[:, j] = (self.rate(t, up) - self.rate(t, down)) / (up[j] - down[j])
        return jac

    # -- the friction modes -----------------------------------------------------------------

    def mode_event(self, y: np.ndarray, tau: np.ndarray) -> bool:
        """A slipping joint turned against its mode, or a stuck one needs more than its
        Coulomb friction."""
        slip = self.slip
        if slip is None:
            return False
        qd = y[self.n : 2 * self.n]
        active = self.coulomb > 0
        if np.any(active & (slip != 0) & (slip * qd < 0)):
            return True
        if not np.any(active & (slip == 0)):
            return False
        try:
            hold = self.mode_dynamics(y[: self.n], qd, tau)[1]
        except _Singular:
            return False  # the integrator says so
        return bool(np.any(active & (slip == 0) & (np.abs(hold) > self.coulomb)))

    def switch_modes(self, t: float, y: np.ndarray) -> np.ndarray:
        """The modes at ``(t, y)``, as ``switch_modes`` in the compiled integrator; the
        state with the velocities of the joints that stick set to zero."""
        n, coulomb = self.n, self.coulomb
        y, slip = np.array(y, dtype=float), self.slip
        rest = (coulomb > 0) & (slip * y[n : 2 * n] <= 0)
        y[n : 2 * n][rest] = 0.0
        slip[rest] = 0
        for _ in range(n):
            try:
                tau = self.force_at(t, y)
                hold = self.mode_dynamics(y[:n], y[n : 2 * n], tau)[1]
            except (_ForceFailure, _Singular):
                break  # the next right-hand side reports it
            excess = np.where((coulomb > 0) & (slip == 0), np.abs(hold) - coulomb, 0.0)
            worst = int(np.argmax(excess))
            if not excess[worst] > 0:
                break
            slip[worst] = 1.0 if hold[worst] > 0 else -1.0
        return y

    # -- the guardrails and the history -----------------------------------------------------

    def check_state(self, y: np.ndarray, tau: np.ndarray) -> Status:
        """The first guardrail ``(y, tau)`` violates (its joint, value and bound in
        ``info``), as ``check_state`` and ``violates`` in the compiled integrator."""
        n = self.n
        if not np.all(np.isfinite(y)):
            self.info["joint"] = int(np.argmin(np.isfinite(y[: 2 * n]))) % n
            self.info["value"] = float("nan")
            return Status.NON_FINITE_STATE
        q, qd = y[:n], y[n : 2 * n]
        lower, upper, velocity, force_limit = self.limits
        for i in range(n):
            for code, bad, value, bound in (
                (Status.LOWER_LIMIT, q[i] < lower[i], q[i], lower[i]),
                (Status.UPPER_LIMIT, q[i] > upper[i], q[i], upper[i]),
                (Status.VELOCITY_LIMIT, abs(qd[i]) > velocity[i], qd[i], velocity[i]),
                (Status.FORCE_LIMIT, abs(tau[i]) > force_limit[i], tau[i], force_limit[i]),
            ):
                if bad:
                    self.info.update(joint=i, value=float(value), bound=float(bound))
                    return code
        return Status.COMPLETED

    def record(self, t: float, y: np.ndarray) -> np.ndarray:
        """Append ``(t, y)`` with its forces and accelerations to the history; the forces."""
        tau, qdd = self.accelerations(t, y)
        self.out_t.append(t)
        self.out_y.append(np.array(y))
        self.out_q.append(tau)
        self.out_a.append(qdd)
        return tau

    def keep(self, t: float, y: np.ndarray) -> np.ndarray:
        """Record ``(t, y)`` even where its forces or accelerations fail (NaN there), as the
        compiled integrator does with the first and the last state of a run."""
        try:
            return self.record(t, y)
        except (_ForceFailure, _Singular):
            self.out_t.append(t)
            self.out_y.append(np.array(y))
            self.out_q.append(np.full(self.n, np.nan))
            self.out_a.append(np.full(self.n, np.nan))
            raise

    def start(self) -> np.ndarray:
        """Set the first modes (slipping the way each joint moves; at rest stuck if it can)
        and record the first state; its forces."""
        if self.slip is not None:
            self.y = self.switch_modes(self.t, self.y)
        return self.keep(self.t, self.y)

    def keep_the_stop(self) -> None:
        """A run stopped between output times keeps its last state too (with NaN forces or
        accelerations where they fail there: the status says why)."""
        if self.out_t and self.out_t[-1] != self.t and np.all(np.isfinite(self.y)):
            with contextlib.suppress(_ForceFailure, _Singular):
                self.keep(self.t, self.y)

    # -- fixed steps: RK4 with the forces held over each step ------------------------------

    def fixed_steps(self, tau, t_end: float, dt: float, every: int, max_steps: int, bar) -> Status:
        """Classical RK4 steps of ``dt`` to ``t_end`` (the last one shorter), the forces
        ``tau`` of each step's start held over it; every ``every``-th state recorded."""
        total = math.ceil((t_end - self.t) / dt - 1e-9)
        t_start = self.t
        status = Status.COMPLETED
        for k in range(1, total + 1):
            if max_steps and self.steps >= max_steps:
                return Status.STEP_BUDGET
            tn = t_end if k == total else t_start + k * dt
            h = tn - self.t
            y_new = self.rk4_step(self.y, h, tau)
            self.steps += 1
            self.stiffness["h"] = h
            tau, _ = self.accelerations(tn, y_new)
            status = self.check_state(y_new, tau)
            if status == Status.NON_FINITE_STATE:
                return status  # the history ends at the last finite state (kept after)
            self.t, self.y = tn, y_new
            if every <= 1 or k % every == 0 or k == total or status:
                self.record(self.t, self.y)
            if status:
                return status
            bar(self.t)
        return status

    def rk4_step(self, y: np.ndarray, h: float, held: np.ndarray) -> np.ndarray:
        """One classical RK4 step of ``h`` from ``y`` with the forces ``held``."""
        k1 = self.held_rate(y, held)
        k2 = self.held_rate(y + h / 2 * k1, held)
        k3 = self.held_rate(y + h / 2 * k2, held)
        k4 = self.held_rate(y + h * k3, held)
        return y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)

    # -- adaptive steps: DOP853 -------------------------------------------------------------

    def solver(self, t_end: float, tolerances: dict, **first_step):
        """scipy's DOP853 (Radau with :meth:`state_jacobian` where the run has a Jacobian)
        from the current instant and state to ``t_end``."""
        from scipy.integrate import DOP853, Radau

        if self.jacobian is not None:
            # The works are quadratures the state drives, out of Radau's error test and Newton
            # test (an infinite atol): their rate q̇·Q carries the force's rounding (a gain Kp
            # times q's last digit), undamped, and with it no Newton iteration would converge.
            atol = self.radau_atol(tolerances["rtol"], tolerances["atol"])
            tolerances = {**tolerances, "atol": atol}
            jac = self.state_jacobian
            return Radau(self.rate, self.t, self.y, t_end, jac=jac, **tolerances, **first_step)
        return DOP853(self.rate, self.t, self.y, t_end, **tolerances, **first_step)

    def adaptive_steps(self, times, t_end: float, tolerances: dict, max_steps: int, bar) -> Status:
        """DOP853 steps to ``t_end``, each accepted one checked and cut at its first
        violation or change of friction mode; the outputs ``times`` sampled on the way."""
        solver = self.solver(t_end, tolerances)
        while solver.status == "running":
            if max_steps and self.steps + self.retried >= max_steps:
                return Status.STEP_BUDGET
            y_old = solver.y
            status = self.try_step(solver)
            if status is None:
                continue  # shrunk to close in on a failure: try again
            if status:
                return status
            if self.jacobian is None:  # DOP853: its stages' coefficients (A, 12 x 12)
                _stiffness_test(self.stiffness, solver, y_old, solver.A, 2 * self.n)
            else:  # Radau's steps are not held by stiffness: no test, the last step kept
                self.stiffness["h"] = solver.t - solver.t_old
            end = self.end_of_step(solver)
            self.sample_outputs(times, solver, end.t_sampled, end.dense)
            self.t, self.y = end.t, end.y
            if end.status:
                if self.out_t[-1] != self.t:
                    self.record(self.t, self.y)
                return end.status
            if end.switching:  # the next step starts at the change, in the new modes
                self.y = self.switch_modes(self.t, self.y)
                self.switches += 1
                if self.t >= t_end:
                    break
                first = min(solver.h_abs, t_end - self.t)
                solver = self.solver(t_end, tolerances, first_step=first)
            elif self.jacobian is not None and self.t < t_end and self.newton_is_noise_bound():
                first = min(solver.h_abs, t_end - self.t)  # on with the raised tolerances
                solver = self.solver(t_end, tolerances, first_step=first)
            bar(self.t)
        return Status.COMPLETED

    def try_step(self, solver) -> Status | None:
        """One step of ``solver``: COMPLETED when accepted, the status when it failed, None
        when a force or the mass matrix failed inside it and the step was shrunk (as the
        compiled integrator closes in on the failure; it stops at a step of 10 ulp)."""
        try:
            message = solver.step()
        except (_ForceFailure, _Singular):
            self.retried += 1
            solver.h_abs *= 0.2
            if solver.h_abs < 10 * np.spacing(solver.t):
                raise
            return None
        if solver.status == "failed":
            if "step size" in str(message):
                return Status.STEP_SIZE_TOO_SMALL
            return Status.NON_FINITE_STATE
        self.steps += 1
        return Status.COMPLETED

    def end_of_step(self, solver) -> _StepEnd:
        """Where the accepted step of ``solver`` ends: at its end, or at the first instant
        that violates a guardrail or changes a friction mode, located on the dense output
        (``dense_prepare``/``dense_eval`` in the compiled integrator)."""
        t_new, y_new = solver.t, solver.y
        tau, _ = self.accelerations(t_new, y_new)
        status = self.check_state(y_new, tau)
        if not (status or self.mode_event(y_new, tau)):
            return _StepEnd(t_new, t_new, y_new, None, status, False)
        dense = solver.dense_output()

        def bad(s: float) -> bool:
            tau = self.force_at(s, dense(s))
            return self.check_state(dense(s), tau) != 0 or self.mode_event(dense(s), tau)

        t_last, t_new = _first_violation(bad, solver.t_old, t_new)
        y_new = dense(t_new)
        tau = self.force_at(t_new, y_new)
        again = self.check_state(y_new, tau)
        switching = False
        if again:
            status = again
        elif self.mode_event(y_new, tau):  # first a change of friction mode: go on
            status, switching = Status.COMPLETED, True
        return _StepEnd(t_last, t_new, y_new, dense, status, switching)

    def sample_outputs(self, times, solver, t_last: float, dense) -> None:
        """Record the output times up to ``t_last`` on the step's dense output (the step's
        end where an output falls on it)."""
        while self.next_output < len(times) and times[self.next_output] <= t_last:
            at = times[self.next_output]
            if at == solver.t:
                y = solver.y
            else:
                dense = dense or solver.dense_output()
                y = dense(at)
            self.record(float(at), y)
            self.next_output += 1

    def result(self, status: Status, every: int) -> dict:
        """The raw result, as the compiled integrator returns it."""
        n = self.n
        return {
            "t": np.array(self.out_t),
            "y": np.array(self.out_y).reshape(-1, self.width),
            "Q": np.array(self.out_q).reshape(-1, n),
            "qdd": np.array(self.out_a).reshape(-1, n),
            "status": Status(status),
            "t_stop": self.t,
            "steps": self.steps,
            "rejected": 0,  # scipy's solver does not count its rejected steps
            "nfev": self.nfev,
            "h": self.stiffness["h"],
            "hlamb": self.stiffness["hlamb"],
            "stiff": self.stiffness["stiff"],
            "every": every,
            "switches": self.switches,
            "njev": self.njev,
            "velocity_atol": None if self.velocity_atol is None else self.velocity_atol.tolist(),
            **self.info,
        }


def _stiffness_test(state: dict, solver, y_old: np.ndarray, a: np.ndarray, m: int) -> None:
    """Hairer's stiffness test of DOP853 after an accepted step of ``solver``: ``h |λ|``
    estimated from the last stage (at t + h) and the new derivative over the first ``m``
    components; above 6.1 in 15 tests, none 6 times running below: stiff."""
    h = solver.t - solver.t_old
    state["h"] = abs(h)
    K = solver.K
    stage = y_old + h * (a[11, :11] @ K[:11])  # the state of the 12th stage, at t + h
    num = float(np.sum((K[12, :m] - K[11, :m]) ** 2))
    den = float(np.sum((solver.y[:m] - stage[:m]) ** 2))
    if not (den > 0 and np.isfinite(num)):
        return
    state["hlamb"] = abs(h) * math.sqrt(num / den)
    if state["hlamb"] > 6.1:
        state["nonsti"] = 0
        state["iasti"] += 1
        if state["iasti"] >= 15:
            state["stiff"] = 1
    else:
        state["nonsti"] += 1
        if state["nonsti"] == 6:
            state["iasti"] = state["stiff"] = 0


def _first_violation(bad: Callable[[float], bool], t0: float, t1: float) -> tuple[float, float]:
    """``(last good, first bad)`` instants of a step, by a scan and bisection (as in C)."""
    lo, hi = t0, t1
    for k in range(1, 33):
        s = t0 + (t1 - t0) * k / 32
        if bad(s):
            hi = s
            break
        lo = s
    for _ in range(60):
        if (hi - lo) <= 1e-15 * (1 + abs(t0)):
            break
        mid = (lo + hi) / 2
        lo, hi = (lo, mid) if bad(mid) else (mid, hi)
    return lo, hi


class _ForceFailure(Exception):
    """The force function raised or returned something that is not n finite numbers."""


class _Singular(Exception):
    """The mass matrix is not positive definite at the state, or (``overflowed``) the state
    is not finite."""

    def __init__(self, overflowed: bool = False) -> None:
        super().__init__()
        self.overflowed = overflowed
