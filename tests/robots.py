"""Random robots for property tests: serial chains of 1-7 links mixing revolute and prismatic
joints about x, y and z, with random constant offsets, masses, centres of mass and physically
valid inertias. Built through the robot-file reader, so the file path is exercised too."""

from __future__ import annotations

import numpy as np

from robomodel.description.robot_file import parse_robot


def _inertia(rng: np.random.Generator) -> list[float]:
    p1, p2 = rng.uniform(0.01, 0.5, size=2)
    p3 = rng.uniform(abs(p1 - p2), p1 + p2)  # triangle inequality of principal moments
    a = rng.normal(size=(3, 3))
    rot, _ = np.linalg.qr(a)
    tensor = rot @ np.diag([p1, p2, p3]) @ rot.T
    return [
        float(tensor[0, 0]),
        float(tensor[1, 1]),
        float(tensor[2, 2]),
        float(tensor[0, 1]),
        float(tensor[0, 2]),
        float(tensor[1, 2]),
    ]


def random_robot_data(seed: int, n: int | None = None, digits: int | None = 3) -> dict:
    """A random robot as the tables of a robot file.

    ``digits`` significant digits per number (few keep the exact rationals small); ``None``
    keeps every float as it prints, ``0.9430148710011196``: arbitrary angles, as files of
    real robots carry them.
    """

    def _round(x: float) -> float:
        return float(x) if digits is None else float(f"{x:.{digits}g}")

    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 8)) if n is None else n
    links = []
    for i in range(1, n + 1):
        q = f"q{i}"
        factors = []
        for _ in range(int(rng.integers(0, 3))):
            kind = rng.choice(["R", "T"])
            axis = rng.choice(["x", "y", "z"])
            factors.append(f"{kind}{axis}({_round(rng.uniform(-1.5, 1.5))})")
        kind = rng.choice(["R", "T"], p=[0.7, 0.3])
        axis = rng.choice(["x", "y", "z"])
        sign = rng.choice(["", "-"])
        offset = _round(rng.uniform(-1, 1)) if rng.random() < 0.3 else 0
        joint = f"{kind}{axis}({sign}{q}{f' + {offset}' if offset else ''})"
        factors.append(joint)
        for _ in range(int(rng.integers(0, 3))):
            kind2 = rng.choice(["R", "T"])
            axis2 = rng.choice(["x", "y", "z"])
            factors.append(f"{kind2}{axis2}({_round(rng.uniform(-0.5, 0.5))})")
        links.append(
            {
                "name": f"link{i}",
                "joint": q,
                "transform": " ".join(factors),
                "mass": _round(rng.uniform(0.5, 5.0)),
                "com": [_round(v) for v in rng.uniform(-0.3, 0.3, size=3)],
                "inertia": [_round(v) for v in _inertia(rng)],
            }
        )
    g = rng.normal(size=3)
    return {
        "name": f"random{seed}",
        "gravity": [_round(v) for v in 9.81 * g / np.linalg.norm(g)],
        "links": links,
        "tool": {"point": [_round(v) for v in rng.uniform(-0.2, 0.2, size=3)]},
    }


def random_robot(seed: int, n: int | None = None, digits: int | None = 3):
    """A random, valid :class:`robomodel.description.robot.Robot`."""
    return parse_robot(random_robot_data(seed, n, digits), source=f"random{seed}.toml")


def chain_robot(n: int):
    """``Rz(q1) Tx(0.1) Ry(q2) Tx(0.1) ...``: no constant rotation, alternating axes — the
    robot whose canonical form grows fastest with n (a URDF arm without fixed rotations)."""
    links = [
        {
            "name": f"l{i}",
            "joint": f"q{i}",
            "transform": f"R{'zy'[(i - 1) % 2]}(q{i}) Tx(0.1)",
            "mass": 1.0,
            "com": [0.05, 0.0, 0.0],
            "inertia": [0.01, 0.02, 0.02, 0.0, 0.0, 0.0],
        }
        for i in range(1, n + 1)
    ]
    return parse_robot({"name": f"chain{n}", "links": links}, source=f"chain{n}.toml")


def wrist_arm():
    """Three parallel z joints and a wrist turned by exact ±π/2: its frames stay small, but
    its canonical dynamics run away (101 s to derive); the bound on M's expansion
    (robomodel.symbolic.form_choice) sends it to the general form before anything is
    derived."""
    transforms = [
        "Rz(q1) Tx(0.3)",
        "Rz(q2) Tx(0.3)",
        "Rz(q3) Tx(0.3)",
        "Rx(pi/2) Rz(q4) Tz(0.1)",
        "Rx(-pi/2) Rz(q5) Tz(0.1)",
        "Rx(pi/2) Rz(q6) Tz(0.1)",
    ]
    links = [
        {
            "name": f"l{i + 1}",
            "joint": f"q{i + 1}",
            "transform": tr,
            "mass": 1.0,
            "com": [0.05, 0.01, 0.02],
            "inertia": [0.01, 0.02, 0.02, 0.0, 0.0, 0.0],
        }
        for i, tr in enumerate(transforms)
    ]
    return parse_robot({"name": "wrist_arm", "links": links}, source="wrist_arm.toml")
