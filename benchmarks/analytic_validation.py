"""The observed accuracy of the method of polynomial transformations (docs/analytic.md).

Prints Markdown tables: frequency and trajectory errors against exact periods (elliptic
integrals) and tight integration for Duffing's oscillator and the pendulum at N = 3..11,
van der Pol's limit-cycle amplitude, and the double pendulum. Run:

    .venv/bin/python benchmarks/analytic_validation.py
"""

from __future__ import annotations

import time

import numpy as np
import scipy.optimize
import sympy as sp
from scipy.integrate import solve_ivp
from scipy.special import ellipk

from robomodel.analytic.normal_form import normal_form
from robomodel.analytic.system import System

ORDERS = (3, 5, 7, 9, 11)
x, v, mu = sp.symbols("x v mu")


def integrate(f, y0, t):
    s = solve_ivp(f, (0, t[-1]), y0, t_eval=t, method="DOP853", rtol=1e-13, atol=1e-13)
    return s.y.T


def oscillator_table(name, rhs_sym, rhs_num, exact_freq, amplitudes):
    system = System.from_sympy([x, v], [v, rhs_sym])
    print(f"\n{name}: |ω − ω_exact| (rad/s) and max |x − x_integrated| over 0..20 s (rad | m)\n")
    print("| A | " + " | ".join(f"N = {n}" for n in ORDERS) + " |")
    print("|---|" + "---|" * len(ORDERS))
    t = np.linspace(0, 20, 2001)
    forms = {n: normal_form(system, order=n) for n in ORDERS}
    for A in amplitudes:
        ref = integrate(lambda _t, y: [y[1], rhs_num(y[0])], [A, 0.0], t)
        cells = []
        for n in ORDERS:
            sol = forms[n].solve([A, 0.0])
            df = abs(sol.frequencies[0] - exact_freq(A))
            dx = np.max(np.abs(sol(t)[:, 0] - ref[:, 0]))
            cells.append(f"{df:.1e} / {dx:.1e}")
        print(f"| {A:g} | " + " | ".join(cells) + " |")


def van_der_pol():
    system = System.from_sympy([x, v], [v, mu * (1 - x**2) * v - x], parameters={mu: 0.0})
    orders = (4, 7, 10, 13)
    print("\nvan der Pol: |peak of x on the limit cycle − integrated| (μ unfolded as a state)\n")
    print("| μ | integrated peak | " + " | ".join(f"N = {n}" for n in orders) + " |")
    print("|---|---|" + "---|" * len(orders))
    forms = {n: normal_form(system, order=n) for n in orders}
    for m in (0.2, 0.1, 0.05):
        s = solve_ivp(lambda _t, y, m=m: [y[1], m * (1 - y[0] ** 2) * y[1] - y[0]],
                      (0, 60 / m), [2.0, 0.0], method="DOP853", rtol=1e-12, atol=1e-12,
                      dense_output=True)  # fmt: skip
        tt = np.linspace(50 / m, 60 / m, 100001)
        i = int(np.argmax(s.sol(tt)[0]))
        r = scipy.optimize.minimize_scalar(
            lambda t, s=s: -s.sol(t)[0],
            bounds=(tt[i - 1], tt[i + 1]),
            method="bounded",
            options={"xatol": 1e-12},
        )
        peak = -r.fun
        cells = []
        for n in orders:
            nf = forms[n]
            mode = int(np.argmax(nf.eigenvalues.imag))
            cycles = [c for c in nf.limit_cycles(mode, parameters={2: m}) if c["stable"]]
            best = min(cycles, key=lambda c: abs(c["peak"][0] - peak))
            cells.append(f"{abs(best['peak'][0] - peak):.1e}")
        print(f"| {m:g} | {peak:.9f} | " + " | ".join(cells) + " |")


def double_pendulum():
    from robomodel.analytic.robot_analysis import analyse
    from robomodel.description.robot_file import load_robot

    robot = load_robot("pendulum2")
    print(
        "\ndouble pendulum (catalog pendulum2), q0 = (0.2, 0.1) rad from rest: max |q − q_int| "
        "over 0..10 s, frequencies\n"
    )
    print("| N | q1 error (rad) | q2 error (rad) | frequencies (rad/s) | time (s) |")
    print("|---|---|---|---|---|")
    for n in (3, 5, 7, 9):
        t0 = time.perf_counter()
        a = analyse(robot, q0=[0.2, 0.1], order=n, t_end=10.0, samples=2001)
        g = a.groups[0]
        e = g.comparison["max_abs_error"]
        freqs = ", ".join(f"{w:.9f}" for w in g.solution.frequencies)
        print(f"| {n} | {e[0]:.1e} | {e[1]:.1e} | {freqs} | {time.perf_counter() - t0:.2f} |")


def main() -> None:
    def duffing_exact(A, eps=1.0):
        m = eps * A**2 / (2 * (1 + eps * A**2))
        return np.pi * np.sqrt(1 + eps * A**2) / (2 * ellipk(m))

    oscillator_table("Duffing x'' + x + x³ = 0", -x - x**3, lambda y: -y - y**3,
                     duffing_exact, (0.1, 0.3, 0.5))  # fmt: skip
    oscillator_table(
        "pendulum x'' + sin x = 0",
        -sp.sin(x),
        lambda y: -np.sin(y),
        lambda A: np.pi / (2 * ellipk(np.sin(A / 2) ** 2)),
        (0.5, 1.0, 1.5),
    )
    van_der_pol()
    double_pendulum()


if __name__ == "__main__":
    main()
