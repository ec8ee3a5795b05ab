"""Robot files (TOML): the catalog, the three ways to write a transform, parameters, and the
validation that turns every mistake into one :class:`RobotFileError` naming the file, the
link and the field. The format is documented in ``docs/robot-file.md``."""

from __future__ import annotations

import copy
import json
import math
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from robomodel.description.robot import dh_transform, mdh_transform
from robomodel.description.robot_file import (
    RobotFileError,
    RobotFileWarning,
    catalog_names,
    catalog_path,
    load_robot,
    parse_robot,
    validate_values,
)
from robomodel.symbolic.kinematics import tool_point, transition_matrices

R = sp.Rational
DOCS = Path(__file__).resolve().parents[2] / "docs" / "robot-file.md"
MP5_KINDS = ["revolute", "revolute", "prismatic", "revolute", "revolute"]


def rsym(name: str) -> sp.Symbol:
    return sp.Symbol(name, real=True)


# --- writing test files ----------------------------------------------------------------------


def _toml_key(key: str) -> str:
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else json.dumps(key)


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)  # a TOML basic string for the plain text used here
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_toml_key(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(v)


def to_toml(data: dict) -> str:
    """Serialize the tables of a robot file (enough TOML for these tests)."""
    lines = []
    tables = {}
    for key, value in data.items():
        if key == "links" or (isinstance(value, dict) and key in ("parameters", "tool")):
            tables[key] = value
        else:
            lines.append(f"{_toml_key(key)} = {_toml_value(value)}")
    if "parameters" in tables:
        lines.append("\n[parameters]")
        lines += [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in tables["parameters"].items()]
    for link in tables.get("links", []):
        lines.append("\n[[links]]")
        lines += [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in link.items()]
    if "tool" in tables:
        lines.append("\n[tool]")
        lines += [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in tables["tool"].items()]
    return "\n".join(lines) + "\n"


def write(tmp_path: Path, data: dict | str, name: str = "robot.toml") -> Path:
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else to_toml(data), encoding="utf-8")
    return path


def mp5_data() -> dict:
    return tomllib.loads(catalog_path("mp5").read_text(encoding="utf-8"))


PLANAR = {
    "name": "planar2",
    "description": "two-link planar arm, both joints about z",
    "gravity": [0.0, -9.81, 0.0],
    "parameters": {"l1": 0.5, "l2": 0.4, "m1": 2.0, "m2": 1.5},
    "links": [
        {
            "name": "upper",
            "joint": "q1",
            "transform": "Rz(q1)",
            "mass": "m1",
            "com": ["l1/2", 0.0, 0.0],
            "inertia": [0.001, "m1*l1^2/12", "m1*l1^2/12", 0.0, 0.0, 0.0],
            "limits": {"lower": -3.0, "upper": 3.0, "velocity": 2.0, "force": 100.0},
        },
        {
            "name": "fore",
            "joint": "q2",
            "transform": "Tx(l1) Rz(q2)",
            "mass": "m2",
            "com": ["l2/2", 0.0, 0.0],
            "inertia": [0.001, "m2*l2^2/12", "m2*l2^2/12", 0.0, 0.0, 0.0],
        },
    ],
    "tool": {"point": ["l2", 0.0, 0.0]},
}


def planar(**top) -> dict:
    data = copy.deepcopy(PLANAR)
    data.update(top)
    return data


def with_link(index: int, **fields) -> dict:
    """PLANAR with fields of link ``index`` (0-based) replaced; ``None`` removes a field."""
    data = planar()
    for key, value in fields.items():
        if value is None:
            data["links"][index].pop(key, None)
        else:
            data["links"][index][key] = value
    return data


def with_params(**params) -> dict:
    data = planar()
    data["parameters"].update(params)
    return data


def load_error(tmp_path: Path, data: dict | str, name: str = "broken.toml", **kw) -> str:
    """Load ``data`` from a file and return the RobotFileError's message.

    ``pytest.raises(RobotFileError)`` lets any other exception type fail the test."""
    path = write(tmp_path, data, name)
    with pytest.raises(RobotFileError) as err:
        load_robot(path, **kw)
    message = str(err.value)
    assert "Traceback" not in message
    assert all("\n" not in line for line in err.value.messages)
    assert message == "\n".join(err.value.messages)
    return message


def assert_mentions(message: str, *parts: str) -> None:
    for part in parts:
        assert part in message, f"{part!r} not in {message!r}"


def matrices_equal(a: list[sp.Matrix], b: list[sp.Matrix]) -> bool:
    return len(a) == len(b) and all(
        sp.simplify(x - y) == sp.zeros(*x.shape) for x, y in zip(a, b, strict=True)
    )


def numeric_matrices(robot, q: np.ndarray) -> list[np.ndarray]:
    subs = dict(zip(robot.q, q, strict=True))
    return [np.array(m.subs(subs).evalf(), dtype=float) for m in transition_matrices(robot)]


# --- the catalog -------------------------------------------------------------------------


def test_catalog_lists_mp5():
    assert "mp5" in catalog_names()
    assert catalog_path("mp5").is_file()


@pytest.mark.parametrize("name", catalog_names())
def test_every_catalog_robot_loads(name):
    robot = load_robot(name)
    assert robot.dof >= 1
    assert robot.source == f"{name}.toml"


def test_mp5_loads():
    robot = load_robot("mp5")
    assert robot.name == "mp5"
    assert robot.dof == 5
    assert [j.kind for j in robot.joints] == MP5_KINDS
    assert [j.name for j in robot.joints] == ["q1", "q2", "q3", "q4", "q5"]
    assert [j.axis for j in robot.joints] == ["z", "x", "x", "x", "x"]
    assert [link.name for link in robot.links] == ["column", "rack", "arm", "wrist", "gripper"]
    assert robot.gravity == (0, 0, R(-981, 100))
    assert robot.tool == (0, 0, 0)
    assert robot.symbolic_parameters == ()


def test_mp5_values_are_exact():
    robot = load_robot("mp5").resolved()
    assert [link.mass for link in robot.links] == [200, 60, 30, 20, 20]
    # i = 0.1 m, the moment about every axis m*i^2/2 = 0.005 m exactly (the paper's terms).
    assert robot.links[0].inertia == (1, 1, 1, 0, 0, 0)
    assert robot.links[4].inertia[:3] == (R(1, 10),) * 3
    a01 = transition_matrices(robot)[0]
    assert a01[2, 3] == R(3, 10)
    assert not any(m.has(sp.Float) for m in transition_matrices(robot))


def test_load_by_path_and_by_name_agree(tmp_path):
    path = write(tmp_path, catalog_path("mp5").read_text(encoding="utf-8"), "copy.toml")
    by_path, by_name = load_robot(path), load_robot("mp5")
    assert by_path.source == "copy.toml"
    assert transition_matrices(by_path) == transition_matrices(by_name)
    assert load_robot(str(path)).dof == 5


def test_parse_robot_from_tables():
    robot = parse_robot(planar(), source="planar.toml")
    assert robot.dof == 2
    assert [j.kind for j in robot.joints] == ["revolute", "revolute"]
    assert robot.links[0].limits.upper == 3.0
    assert robot.links[1].limits.upper is None
    assert robot.resolved().tool == (R(2, 5), 0, 0)


def test_defaults():
    data = {"links": [{"joint": "q1", "transform": "Tz(q1)"}]}
    robot = parse_robot(data, source="bare.toml")
    assert robot.name == "bare"  # from the file name
    assert robot.links[0].name == "link1"
    assert robot.links[0].mass == 0
    assert robot.links[0].com == (0, 0, 0)
    assert robot.links[0].inertia == (0,) * 6
    assert robot.gravity == (0, 0, R(-981, 100))
    assert robot.tool == (0, 0, 0)
    assert robot.joints[0].kind == "prismatic"


# --- transforms, DH and modified DH ---------------------------------------------------------

MP5_DH = [
    {"theta": "q1", "d": "a1", "alpha": "-pi/2"},  # Rz(q1) Tz(a1) Rx(-pi/2)
    {"theta": "-pi/2", "d": "a2", "alpha": "q2"},  # the paper's q2 sits in alpha
    {"a": "q3"},  # and its q3 in a
    {"a": "a4", "alpha": "q4"},
    {"theta": "-pi/2", "d": "a5", "alpha": "q5"},
]


def _mp5_with(tables: list[tuple[str, dict] | None]) -> dict:
    data = mp5_data()
    for link, table in zip(data["links"], tables, strict=True):
        if table is not None:
            key, row = table
            del link["transform"]
            link[key] = row
    return data


def test_mp5_written_with_dh_has_the_same_transition_matrices(tmp_path):
    path = write(tmp_path, _mp5_with([("dh", row) for row in MP5_DH]), "mp5_dh.toml")
    robot, reference = load_robot(path), load_robot("mp5")
    assert [j.kind for j in robot.joints] == MP5_KINDS
    assert matrices_equal(transition_matrices(robot), transition_matrices(reference))


def test_mp5_written_with_mdh_has_the_same_transition_matrices(tmp_path):
    # Modified DH is Rx(alpha) Tx(a) Rz(theta) Tz(d): links 3 and 4 of mp5 fit it (a shift
    # along x commutes with a rotation about x); links 1, 2 and 5 stay in standard DH.
    tables = [
        ("dh", MP5_DH[0]),
        ("dh", MP5_DH[1]),
        ("mdh", {"a": "q3"}),
        ("mdh", {"alpha": "q4", "a": "a4"}),
        ("dh", MP5_DH[4]),
    ]
    path = write(tmp_path, _mp5_with(tables), "mp5_mdh.toml")
    robot, reference = load_robot(path), load_robot("mp5")
    assert [j.kind for j in robot.joints] == MP5_KINDS
    assert robot.joints[3].position == 0  # Rx(q4) comes first in modified DH
    assert matrices_equal(transition_matrices(robot), transition_matrices(reference))
    rng = np.random.default_rng(5)
    for _ in range(3):
        q = rng.uniform(-2, 2, size=5)
        for a, b in zip(numeric_matrices(robot, q), numeric_matrices(reference, q), strict=True):
            np.testing.assert_allclose(a, b, atol=1e-12)


def _one_link(key: str, row: dict) -> dict:
    return {
        "parameters": {"d1": 0.3, "a1": 0.2, "al": "pi/3"},
        "links": [{"joint": "q1", key: row}],
    }


@pytest.mark.parametrize(
    ("key", "row", "transform"),
    [
        ("dh", {"theta": "q1", "d": "d1", "a": "a1", "alpha": "al"}, "Rz(q1) Tz(d1) Tx(a1) Rx(al)"),
        ("dh", {"theta": 0.4, "d": "q1", "a": "a1", "alpha": "al"}, "Rz(0.4) Tz(q1) Tx(a1) Rx(al)"),
        (
            "mdh",
            {"theta": "q1", "d": "d1", "a": "a1", "alpha": "al"},
            "Rx(al) Tx(a1) Rz(q1) Tz(d1)",
        ),
        (
            "mdh",
            {"theta": 0.4, "d": "d1", "a": "q1", "alpha": "al"},
            "Rx(al) Tx(q1) Rz(0.4) Tz(d1)",
        ),
    ],
)
def test_dh_and_mdh_orders(key, row, transform):
    from_table = parse_robot(_one_link(key, row), source="t.toml")
    explicit = parse_robot(
        {**_one_link(key, row), "links": [{"joint": "q1", "transform": transform}]},
        source="t.toml",
    )
    assert [str(f) for f in from_table.links[0].transform] == [
        str(f) for f in explicit.links[0].transform
    ]
    assert transition_matrices(from_table) == transition_matrices(explicit)


@pytest.mark.parametrize(
    ("slot", "kind", "axis"),
    [
        ("theta", "revolute", "z"),
        ("d", "prismatic", "z"),
        ("a", "prismatic", "x"),
        ("alpha", "revolute", "x"),
    ],
)
@pytest.mark.parametrize("key", ["dh", "mdh"])
def test_joint_type_follows_the_dh_slot(key, slot, kind, axis):
    row = {"theta": 0.1, "d": 0.2, "a": 0.3, "alpha": 0.4, slot: "q1"}
    joint = parse_robot({"links": [{"joint": "q1", key: row}]}, source="t.toml").joints[0]
    assert (joint.kind, joint.axis) == (kind, axis)
    order = ["theta", "d", "a", "alpha"] if key == "dh" else ["alpha", "a", "theta", "d"]
    assert joint.position == order.index(slot)


def test_dh_drops_zero_factors():
    q = rsym("q1")
    assert [str(f) for f in dh_transform(q, 0, 0, 0)] == ["Rz(q1)"]
    assert [str(f) for f in mdh_transform(0, 0, q, 0)] == ["Tx(q1)"]
    robot = parse_robot({"links": [{"joint": "q1", "dh": {"a": "q1"}}]}, source="t.toml")
    assert [str(f) for f in robot.links[0].transform] == ["Tx(q1)"]


@pytest.mark.parametrize(
    ("factor", "kind", "axis"),
    [
        ("Rx", "revolute", "x"),
        ("Ry", "revolute", "y"),
        ("Rz", "revolute", "z"),
        ("Tx", "prismatic", "x"),
        ("Ty", "prismatic", "y"),
        ("Tz", "prismatic", "z"),
    ],
)
def test_joint_type_follows_the_factor(factor, kind, axis):
    robot = parse_robot(
        {"links": [{"joint": "q1", "transform": f"Tz(0.1) * {factor}(q1) Rx(pi/2)"}]},
        source="t.toml",
    )
    joint = robot.joints[0]
    assert (joint.kind, joint.axis, joint.position) == (kind, axis, 1)
    assert joint.unit == ("rad" if kind == "revolute" else "m")


@pytest.mark.parametrize(
    ("transform", "sign", "offset"),
    [
        ("Rz(q1)", 1, 0),
        ("Rz(-q1)", -1, 0),
        ("Rz(q1 + pi/2)", 1, sp.pi / 2),
        ("Rz(pi/2 + q1)", 1, sp.pi / 2),
        ("Rz(q1 - 0.25)", 1, R(-1, 4)),
        ("Rz(-q1 + pi)", -1, sp.pi),
        ("Rz(-(q1 - 0.5))", -1, R(1, 2)),
        ("Tx(a2 - q1)", -1, rsym("a2")),
        ("Tx((q1 + a2)/1)", 1, rsym("a2")),
    ],
)
def test_offsets_and_signs(transform, sign, offset):
    data = {"parameters": {"a2": 0.2}, "links": [{"joint": "q1", "transform": transform}]}
    joint = parse_robot(data, source="t.toml").joints[0]
    assert joint.sign == sign
    assert sp.simplify(joint.offset - offset) == 0


def test_offset_parameter_is_resolved():
    data = {"parameters": {"a2": 0.2}, "links": [{"joint": "q1", "transform": "Tx(q1 + a2)"}]}
    robot = parse_robot(data, source="t.toml").resolved()
    assert robot.joints[0].offset == R(1, 5)


def test_offset_and_sign_in_dh():
    data = {"links": [{"joint": "q1", "dh": {"theta": "-q1 + pi/2", "a": 0.1}}]}
    joint = parse_robot(data, source="t.toml").joints[0]
    assert (joint.sign, joint.offset, joint.position) == (-1, sp.pi / 2, 0)


def test_factor_separators():
    data = {"links": [{"joint": "q1", "transform": "Rz(q1)*Tz(0.3)  Rx(-pi/2)·Tx(0.1)"}]}
    factors = parse_robot(data, source="t.toml").links[0].transform
    assert [str(f) for f in factors] == ["Rz(q1)", "Tz(0.3)", "Rx(-pi/2)", "Tx(0.1)"]


# --- parameters --------------------------------------------------------------------------


def test_symbolic_value_in_file(tmp_path):
    data = mp5_data()
    data["parameters"]["a2"] = "symbolic"
    data["parameters"]["m5"] = "symbolic"
    robot = load_robot(write(tmp_path, data, "sym.toml"))
    assert robot.parameters["a2"] is None
    assert set(robot.symbolic_parameters) == {rsym("a2"), rsym("m5")}
    a12 = transition_matrices(robot)[1]
    assert a12[2, 3] == rsym("a2")
    resolved = robot.resolved()
    assert resolved.links[4].mass == rsym("m5")
    assert resolved.links[4].inertia[0] == rsym("m5") / 200
    assert resolved.links[3].mass == 20


def test_require_numeric_names_every_symbol_left_but_the_run_time_ones():
    robot = load_robot("mp5", symbolic=["m5", "a2"])
    assert robot.symbols_left() == (rsym("a2"), rsym("m5"))  # sorted by name
    with pytest.raises(ValueError, match="symbolic parameters first: a2, m5$"):
        robot.require_numeric()
    with pytest.raises(ValueError, match="first: a2$"):
        robot.require_numeric(["m5"])
    robot.require_numeric(["m5", rsym("a2")])  # names or symbols
    load_robot("mp5").require_numeric()
    # symbols no parameter declares count too (the masses of with_symbolic_inertia)
    inertial = load_robot("mp5").with_symbolic_inertia()
    assert inertial.symbolic_parameters == ()
    assert "m1" in {str(s) for s in inertial.symbols_left()}
    with pytest.raises(ValueError, match="Ixx1"):
        inertial.require_numeric()


def test_symbolic_argument():
    robot = load_robot("mp5", symbolic=["a2", "m5"])
    assert set(robot.symbolic_parameters) == {rsym("a2"), rsym("m5")}
    assert transition_matrices(robot)[1][2, 3] == rsym("a2")
    assert transition_matrices(robot)[0][2, 3] == R(3, 10)
    assert robot.resolved().links[4].mass == rsym("m5")


def test_symbolic_all():
    robot = load_robot("mp5", symbolic=["all"])
    assert {str(s) for s in robot.symbolic_parameters} == set(mp5_data()["parameters"])
    assert robot.resolved().links[0].inertia[0] == rsym("m1") * rsym("i") ** 2 / 2


def test_symbolic_inertia_is_not_checked_until_numeric():
    # m1 left symbolic: the inertia m1*i^2/2 cannot be checked, and that is not an error.
    robot = load_robot("mp5", symbolic=["m1"])
    validate_values(robot)
    with pytest.raises(RobotFileError, match="field 'mass'"):
        load_robot("mp5", symbolic=["m1"], values={"m1": -1.0})


def test_values_override():
    robot = load_robot("mp5", values={"a2": 0.25, "m5": 10})
    a12 = transition_matrices(robot)[1]
    assert float(a12[2, 3]) == 0.25
    resolved = robot.resolved()
    assert resolved.links[4].mass == 10
    assert float(resolved.links[4].inertia[0]) == pytest.approx(0.05)
    assert transition_matrices(load_robot("mp5"))[1][2, 3] == R(1, 5)  # the file is untouched


def test_values_override_propagates_to_referencing_parameters(tmp_path):
    data = planar()
    data["parameters"]["l2"] = "l1 - 0.1"
    robot = load_robot(write(tmp_path, data), values={"l1": 0.9})
    assert float(robot.resolved().tool[0]) == pytest.approx(0.8)


def test_values_can_give_a_symbolic_parameter_a_number(tmp_path):
    data = planar()
    data["parameters"]["l1"] = "symbolic"
    robot = load_robot(write(tmp_path, data), values={"l1": 0.5})
    assert robot.symbolic_parameters == ()
    assert float(transition_matrices(robot)[1][0, 3]) == 0.5


def test_values_override_is_exact():
    robot = load_robot("mp5", values={"a2": 0.1})
    assert transition_matrices(robot)[1][2, 3] == R(1, 10)


def test_values_given_as_expressions_use_the_safe_parser():
    robot = load_robot("mp5", values={"a2": "a1 + 0.05"})
    assert transition_matrices(robot)[1][2, 3] == R(7, 20)
    with pytest.raises(RobotFileError):
        load_robot("mp5", values={"a2": "__import__('os').getpid()"})


@pytest.mark.parametrize(
    ("kw", "field"),
    [({"symbolic": ["a3"]}, "a3"), ({"values": {"mm5": 1.0}}, "mm5"), ({"symbolic": ["x"]}, "x")],
)
def test_unknown_parameter_in_arguments(kw, field):
    with pytest.raises(RobotFileError) as err:
        load_robot("mp5", **kw)
    assert_mentions(str(err.value), "mp5.toml", f"no parameter '{field}'")


def test_unknown_parameter_in_arguments_has_hint():
    with pytest.raises(RobotFileError, match=r"did you mean 'm5'\?"):
        load_robot("mp5", values={"mm5": 1.0})


def test_parameters_referencing_parameters(tmp_path):
    data = planar()
    data["parameters"] = {
        "c": "2*b",  # refers to one defined below it: order does not matter
        "b": "a + 0.05",
        "a": 0.2,
        "l1": "c",
        "l2": "sqrt(a^2 + b^2)",
        "m1": 2.0,
        "m2": "m1 * 0.75",
    }
    robot = load_robot(write(tmp_path, data))
    values = robot.parameter_values()
    assert values[rsym("c")] == R(1, 2)
    assert values[rsym("l1")] == R(1, 2)
    assert values[rsym("m2")] == R(3, 2)
    assert sp.simplify(values[rsym("l2")] - sp.sqrt(R(1, 25) + R(1, 16))) == 0
    assert transition_matrices(robot)[1][0, 3] == R(1, 2)


def test_parameters_referencing_symbolic_parameters(tmp_path):
    data = planar()
    data["parameters"].update(l1="symbolic", l2="l1 * 0.8")
    robot = load_robot(write(tmp_path, data))
    l1 = rsym("l1")
    assert robot.symbolic_parameters == (l1,)
    assert robot.resolved().tool[0] == R(4, 5) * l1


def test_parameter_cycle_is_an_error(tmp_path):
    data = planar()
    data["parameters"].update(a="b + 1", b="c * 2", c="a", l1="a")
    message = load_error(tmp_path, data, "cycle.toml")
    assert_mentions(message, "cycle.toml", "parameters refer to each other", "a, b, c")


def test_parameter_referring_to_itself_is_an_error(tmp_path):
    message = load_error(tmp_path, with_params(l1="l1 + 1"), "self.toml")
    assert_mentions(message, "self.toml", "parameter 'l1'", "unknown name 'l1'")


def test_symbolic_argument_on_a_referenced_parameter(tmp_path):
    data = planar()
    data["parameters"].update(l2="l1 * 2")
    robot = load_robot(write(tmp_path, data), symbolic=["l1"])
    assert robot.resolved().tool[0] == 2 * rsym("l1")


# --- every mistake is a RobotFileError naming file, link and field ------------------------

# (data, the parts the message must contain). Link 2 is "fore" in PLANAR.
ERROR_CASES = {
    "unknown transform": (
        with_link(1, transform="Tx(l1) Rw(q2)"),
        ["link 2", "'fore'", "field 'transform'", "unknown transform 'Rw'"],
    ),
    "lower-case transform": (
        with_link(1, transform="Tx(l1) rz(q2)"),
        ["link 2", "field 'transform'", "unknown transform 'rz'"],
    ),
    "unbalanced parentheses": (
        with_link(1, transform="Tx(l1) Rz(q2"),
        ["link 2", "field 'transform'", "unbalanced"],
    ),
    "empty transform": (
        with_link(1, transform="  "),
        ["link 2", "field 'transform'", "empty"],
    ),
    "transform not a string": (
        with_link(1, transform=["Rz(q2)"]),
        ["link 2", "field 'transform'", "must be a string"],
    ),
    "no joint variable": (
        with_link(1, transform="Tx(l1) Rz(0.3)"),
        ["link 2", "field 'transform'", "no factor holds the joint variable 'q2'"],
    ),
    "two joint variables": (
        with_link(1, transform="Tx(q2) Rz(q2)"),
        ["link 2", "field 'transform'", "'q2' appears in 2 factors"],
    ),
    "joint variable scaled": (
        with_link(1, transform="Tx(l1) Rz(2*q2)"),
        ["link 2", "field 'transform'", "must enter as q2, -q2 or q2 + offset"],
    ),
    "joint variable inside a function": (
        with_link(1, transform="Tx(l1) Rz(sin(q2))"),
        ["link 2", "field 'transform'", "must enter as"],
    ),
    "joint variable times a parameter": (
        with_link(1, transform="Tx(l1) Rz(l1*q2)"),
        ["link 2", "field 'transform'", "must enter as"],
    ),
    "joint variable of another link": (
        with_link(1, transform="Tx(l1) Rz(q2 + q1)"),
        ["link 2", "field 'transform'", "'q1', the joint variable of link 1"],
    ),
    "joint variable of a later link": (
        with_link(0, transform="Rz(q1) Tx(q2)"),
        ["link 1", "'upper'", "field 'transform'", "'q2', the joint variable of link 2"],
    ),
    "joint variable of another link in dh": (
        with_link(1, transform=None, dh={"theta": "q2", "a": "q1"}),
        ["link 2", "field 'dh'", "'q1', the joint variable of link 1"],
    ),
    "repeated joint name": (
        with_link(1, joint="q1"),
        ["link 2", "field 'joint'", "'q1' is already the joint of link 1"],
    ),
    "missing joint": (
        with_link(1, joint=None),
        ["link 2", "field 'joint'", "needs the name of the joint variable"],
    ),
    "joint not a name": (
        with_link(1, joint="q 2"),
        ["link 2", "field 'joint'"],
    ),
    "joint named like a parameter": (
        with_link(1, joint="l1", transform="Rz(l1)"),
        ["link 2", "field 'joint'", "'l1' is a parameter"],
    ),
    "joint named like a constant": (
        with_link(1, joint="pi", transform="Rz(pi)"),
        ["link 2", "field 'joint'", "reserved"],
    ),
    "no transform": (
        with_link(1, transform=None),
        ["link 2", "'fore'", "give exactly one of 'transform', 'dh' or 'mdh'"],
    ),
    "transform and dh": (
        with_link(1, dh={"theta": "q2"}),
        ["link 2", "give exactly one of 'transform', 'dh' or 'mdh'"],
    ),
    "dh not a table": (
        with_link(1, transform=None, dh="q2"),
        ["link 2", "field 'dh'", "must be a table"],
    ),
    "unknown dh key": (
        with_link(1, transform=None, dh={"theta": "q2", "alfa": 0.1}),
        ["link 2", "field 'dh'", "unknown key 'alfa'", "did you mean 'alpha'?"],
    ),
    "unknown mdh key": (
        with_link(1, transform=None, mdh={"thetta": "q2"}),
        ["link 2", "field 'mdh'", "unknown key 'thetta'", "did you mean 'theta'?"],
    ),
    "bad dh value": (
        with_link(1, transform=None, dh={"theta": "q2", "a": "l3"}),
        ["link 2", "field 'dh.a'", "unknown name 'l3'"],
    ),
    "negative mass": (
        with_link(1, mass=-1.5),
        ["link 2", "'fore'", "field 'mass'", "must not be negative", "-1.5"],
    ),
    "negative mass through a parameter": (
        with_params(m2=-2.0),
        ["link 2", "field 'mass'", "must not be negative"],
    ),
    "mass not a number": (
        with_link(1, mass=True),
        ["link 2", "field 'mass'", "expected a number or an expression"],
    ),
    "inertia not PSD": (
        with_link(1, inertia=[1.0, 1.0, 1.0, 2.0, 0.0, 0.0]),
        ["link 2", "field 'inertia'", "not positive semi-definite"],
    ),
    "inertia with a negative moment": (
        with_link(1, inertia=[-0.1, 0.2, 0.2, 0.0, 0.0, 0.0]),
        ["link 2", "field 'inertia'", "not positive semi-definite"],
    ),
    "inertia with a tiny negative moment": (
        with_link(1, inertia=[-1e-12, 1e-9, 1e-9, 0.0, 0.0, 0.0]),
        ["link 2", "field 'inertia'", "not positive semi-definite"],
    ),
    "inertia wrong length": (
        with_link(1, inertia=[0.1, 0.1, 0.1]),
        ["link 2", "field 'inertia'", "expected a list of 6 values"],
    ),
    "com wrong length": (
        with_link(1, com=[0.0, 0.0]),
        ["link 2", "field 'com'", "expected a list of 3 values"],
    ),
    "infinite mass": (with_link(1, mass=math.inf), ["link 2", "field 'mass'", "finite"]),
    "nan mass": (with_link(1, mass=math.nan), ["link 2", "field 'mass'", "finite"]),
    "overflowing mass": (with_link(1, mass="1e999"), ["link 2", "field 'mass'", "finite"]),
    "mass that overflows a float": (
        with_link(1, mass="1e308*10"),
        ["link 2", "field 'mass'", "finite"],
    ),
    "nan com": (with_link(1, com=[0.0, math.nan, 0.0]), ["link 2", "field 'com'", "finite"]),
    "infinite inertia": (
        with_link(1, inertia=[math.inf, 1.0, 1.0, 0.0, 0.0, 0.0]),
        ["link 2", "field 'inertia'", "finite"],
    ),
    "infinite transform": (
        with_link(1, transform="Tx(1e999) Rz(q2)"),
        ["link 2", "field 'transform'", "finite"],
    ),
    "division by zero in a transform": (
        with_link(1, transform="Tx(1/(l1 - l1)) Rz(q2)"),
        ["link 2", "field 'transform'", "division by zero"],
    ),
    "a parameter that makes a transform infinite": (
        planar(
            parameters={**PLANAR["parameters"], "z": 0.0},
            links=[PLANAR["links"][0], {**PLANAR["links"][1], "transform": "Tx(1/z) Rz(q2)"}],
        ),
        ["link 2", "field 'transform'", "not finite"],
    ),
    "a parameter that makes a mass infinite": (
        planar(
            parameters={**PLANAR["parameters"], "z": 0.0},
            links=[PLANAR["links"][0], {**PLANAR["links"][1], "mass": "1/z"}],
        ),
        ["link 2", "field 'mass'", "finite"],
    ),
    "unknown link key": (
        with_link(1, mas=1.0),
        ["link 2", "'fore'", "unknown key 'mas'", "did you mean 'mass'?"],
    ),
    "unknown limits key": (
        with_link(1, limits={"lowr": -1.0}),
        ["link 2", "field 'limits'", "unknown key 'lowr'", "did you mean 'lower'?"],
    ),
    "limits not numbers": (
        with_link(1, limits={"lower": "x"}),
        ["link 2", "field 'limits'.lower", "finite number"],
    ),
    "infinite limit": (
        with_link(1, limits={"upper": math.inf}),
        ["link 2", "field 'limits'.upper", "finite number"],
    ),
    "limits in the wrong order": (
        with_link(1, limits={"lower": 1.0, "upper": -1.0}),
        ["link 2", "field 'limits'", "must be below upper"],
    ),
    "negative velocity limit": (
        with_link(1, limits={"velocity": -1.0}),
        ["link 2", "field 'limits'.velocity", "must be positive"],
    ),
    "unknown name in an expression": (
        with_link(1, com=["l12/2", 0.0, 0.0]),
        ["link 2", "field 'com'", "unknown name 'l12'", "(did you mean"],
    ),
    "unsafe expression": (
        with_link(1, mass="__import__('os').getpid()"),
        ["link 2", "field 'mass'", "unknown function '__import__"],
    ),
    "attribute access": (
        with_link(1, mass="m2.__class__"),
        ["link 2", "field 'mass'", "is not allowed"],
    ),
    "joint variable in mass": (
        with_link(1, mass="m2 + q2"),
        ["link 2", "field 'mass'", "'q2'"],
    ),
    "joint variable in com": (
        with_link(1, com=["q2", 0.0, 0.0]),
        ["link 2", "field 'com'", "'q2'"],
    ),
    "joint variable in inertia": (
        with_link(1, inertia=[0.1, 0.1, "0.1*cos(q1)", 0.0, 0.0, 0.0]),
        ["link 2", "field 'inertia'", "'q1'"],
    ),
}

TOP_ERROR_CASES = {
    "unknown top key": (
        planar(gravty=[0.0, 0.0, -9.81]),
        ["unknown key 'gravty'", "did you mean 'gravity'?"],
    ),
    "unknown tool key": (
        planar(tool={"pont": [0.0, 0.0, 0.0]}),
        ["[tool]", "unknown key 'pont'", "did you mean 'point'?"],
    ),
    "tool point wrong length": (planar(tool={"point": [0.0]}), ["tool.point", "3 values"]),
    "joint variable in tool": (planar(tool={"point": ["q2", 0.0, 0.0]}), ["tool.point", "'q2'"]),
    "gravity wrong length": (planar(gravity=[0.0, -9.81]), ["gravity", "3 values"]),
    "infinite gravity": (planar(gravity=[0.0, -math.inf, 0.0]), ["gravity", "finite"]),
    "joint variable in gravity": (planar(gravity=[0.0, "q1", 0.0]), ["gravity", "'q1'"]),
    "empty name": (planar(name=""), ["field 'name'"]),
    "description not a string": (planar(description=3), ["field 'description'"]),
    "no links": (planar(links=[]), ["[[links]]"]),
    "parameter not finite": (with_params(l1=math.inf), ["parameter 'l1'", "finite"]),
    "parameter unknown name": (with_params(l2="l11 * 2"), ["parameter 'l2'", "unknown name"]),
    "parameter reserved name": (with_params(pi=3.0), ["parameter 'pi'", "reserved"]),
    "parameter named like a function": (with_params(sin=3.0), ["parameter 'sin'", "reserved"]),
    "parameter not an identifier": (with_params(**{"a b": 1.0}), ["parameter 'a b'"]),
}


@pytest.mark.parametrize("case", list(ERROR_CASES))
def test_link_errors_name_file_link_and_field(tmp_path, case):
    data, parts = ERROR_CASES[case]
    message = load_error(tmp_path, data, "broken_arm.toml")
    assert message.startswith("broken_arm.toml: ")
    assert_mentions(message, *parts)


@pytest.mark.parametrize("case", list(TOP_ERROR_CASES))
def test_top_level_errors_name_file_and_field(tmp_path, case):
    data, parts = TOP_ERROR_CASES[case]
    message = load_error(tmp_path, data, "broken_arm.toml")
    assert message.startswith("broken_arm.toml: ")
    assert_mentions(message, *parts)


def test_errors_from_parse_robot_name_the_source():
    with pytest.raises(RobotFileError, match=r"^tables\.toml: link 2 'fore', field 'mass'"):
        parse_robot(with_link(1, mass=-1.0), source="tables.toml")


def test_every_mistake_of_a_file_is_reported_in_one_run(tmp_path):
    data = with_link(1, mass=-1.0, mas=2.0)
    data["links"].append(
        {**PLANAR["links"][1], "joint": "q3", "name": "hand", "transform": "Tx(l2) Rw(q3)"}
    )
    data["links"][0]["com"] = [0.0, 0.0]
    data["gravity"] = [0.0, "g0", 0.0]
    path = write(tmp_path, data, "many.toml")
    with pytest.raises(RobotFileError) as err:
        load_robot(path)
    lines = err.value.messages
    expected = [
        ("link 1", "field 'com'", "expected a list of 3 values"),
        ("link 2", "unknown key 'mas'"),
        ("link 3", "field 'transform'", "unknown transform 'Rw'"),
        ("gravity", "unknown name 'g0'"),
    ]
    assert len(lines) == len(expected), lines
    for line, parts in zip(lines, expected, strict=True):
        assert line.startswith("many.toml: ")
        assert_mentions(line, *parts)
    # once the structure is right, the values are checked together as well
    data = with_link(1, mass=-1.0)
    data["links"][0]["mass"] = -2.0
    with pytest.raises(RobotFileError) as err:
        load_robot(write(tmp_path, data, "masses.toml"))
    assert [("link 1" in m, "link 2" in m) for m in err.value.messages] == [
        (True, False),
        (False, True),
    ]


def test_an_impossible_published_inertia_is_accepted_with_a_warning(tmp_path):
    data = with_link(1, inertia=[0.1, 0.1, 0.3, 0.0, 0.0, 0.0])
    with pytest.warns(RobotFileWarning) as caught:
        robot = load_robot(write(tmp_path, data, "puma_like.toml"))
    assert robot.links[1].inertia[2] == sp.Rational(3, 10)
    (warning,) = caught
    assert_mentions(
        str(warning.message), "puma_like.toml", "link 2 'fore'", "triangle inequality",
        "0.3 > 0.1 + 0.1",
    )  # fmt: skip


def test_a_long_or_multiline_value_stays_one_short_line(tmp_path):
    data = with_link(1, mass="m2 +\n" + "x" * 10_000)
    message = load_error(tmp_path, data)
    assert len(message) <= 300 and "link 2" in message


def test_a_file_with_a_byte_order_mark_is_read(tmp_path):
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + catalog_path("mp5").read_bytes())
    assert load_robot(path).dof == 5


def test_invalid_toml(tmp_path):
    message = load_error(tmp_path, 'name = "arm"\n[[links]\njoint = "q1"\n', "syntax.toml")
    assert_mentions(message, "syntax.toml", "not valid TOML", "line 2")


def test_invalid_utf8(tmp_path):
    path = tmp_path / "latin1.toml"
    path.write_bytes(b'name = "\xe9"\n')
    with pytest.raises(RobotFileError, match="latin1.toml"):
        load_robot(path)


def test_missing_file(tmp_path):
    with pytest.raises(RobotFileError) as err:
        load_robot(tmp_path / "nowhere.toml")
    assert_mentions(str(err.value), "nowhere.toml", "no such robot file")


def test_unknown_catalog_name_has_hint():
    with pytest.raises(RobotFileError) as err:
        load_robot("mp4")
    assert_mentions(str(err.value), "mp4", "did you mean 'mp5'?", "catalog: ")


def test_links_not_tables(tmp_path):
    message = load_error(tmp_path, "links = [1, 2]\n", "links.toml")
    assert_mentions(message, "links.toml", "link 1 must be a table")


def test_robot_file_error_is_a_value_error():
    assert issubclass(RobotFileError, ValueError)


def test_link_name_must_be_a_string():
    with pytest.raises(RobotFileError, match="field 'name'"):
        parse_robot(with_link(1, name=["fore"]), source="t.toml")


@pytest.mark.parametrize("where", ["joint", "parameter"])
def test_names_colliding_with_derived_symbols_are_rejected(where):
    if where == "joint":
        data = with_link(1, joint="qd1", transform="Tx(l1) Rz(qd1)")
    else:
        data = with_params(qd1="symbolic")
    with pytest.raises(RobotFileError):
        parse_robot(data, source="t.toml")


def test_very_long_expression_is_a_robot_file_error(tmp_path):
    load_error(tmp_path, with_link(1, mass="+".join(["0.001"] * 3000)))


# Wrong types anywhere: the reader either accepts the file or raises RobotFileError.
JUNK = [
    True,
    0,
    -1,
    1e308,
    math.inf,
    "",
    "(",
    "q1",
    "q2",
    "1e999",
    "symbolic",
    "Rz(q2)",
    "sin(",
    "1/0",
    [],
    [1, 2],
    ["q2"] * 3,
    [[1]] * 3,
    [True] * 6,
    {},
    {"x": 1},
    {"theta": "q2"},
    {"lower": True},
]
LINK_FIELDS = ["joint", "transform", "dh", "mdh", "mass", "com", "inertia", "limits"]
TOP_FIELDS = ["name", "description", "gravity", "parameters", "links", "tool"]


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.one_of(
        st.tuples(st.just("link"), st.sampled_from(LINK_FIELDS), st.sampled_from(JUNK)),
        st.tuples(st.just("top"), st.sampled_from(TOP_FIELDS), st.sampled_from(JUNK)),
        st.tuples(st.just("param"), st.sampled_from(["l1", "m2", "new"]), st.sampled_from(JUNK)),
        st.tuples(st.just("tool"), st.just("point"), st.sampled_from(JUNK)),
    )
)
def test_junk_values_give_robot_file_error_or_a_robot(change):
    where, key, value = change
    data = planar()
    if where == "link":
        data["links"][1][key] = copy.deepcopy(value)
    elif where == "top":
        data[key] = copy.deepcopy(value)
    elif where == "param":
        data["parameters"][key] = copy.deepcopy(value)
    else:
        data["tool"] = {key: copy.deepcopy(value)}
    try:
        robot = parse_robot(data, source="junk.toml")
    except RobotFileError as exc:
        assert str(exc).startswith("junk.toml")
        return
    transition_matrices(robot)
    str(robot)


# --- the documentation's examples ---------------------------------------------------------


def _doc_robots() -> list[str]:
    """The complete robot files among the documentation's TOML blocks (not the snippets)."""
    text = DOCS.read_text(encoding="utf-8")
    robots = []
    for block in re.findall(r"```toml\n(.*?)```", text, flags=re.S):
        try:
            data = tomllib.loads(block)
        except tomllib.TOMLDecodeError:
            continue  # a snippet showing alternatives of one key
        if "name" in data and "links" in data:
            robots.append(block)
    return robots


@pytest.mark.skipif(not DOCS.is_file(), reason="docs/robot-file.md not present")
def test_documented_examples_load(tmp_path):
    robots = _doc_robots()
    assert len(robots) >= 2
    loaded = {}
    for k, block in enumerate(robots):
        robot = load_robot(write(tmp_path, block, f"doc{k}.toml"))
        loaded[robot.name] = robot
    assert "mp5" in loaded
    assert [j.kind for j in loaded["mp5"].joints] == MP5_KINDS
    assert matrices_equal(
        transition_matrices(loaded["mp5"]), transition_matrices(load_robot("mp5"))
    )
    assert "planar2" in loaded
    arm = loaded["planar2"]
    assert [j.kind for j in arm.joints] == ["revolute", "revolute"]
    q1, q2 = arm.q
    expected = [
        R(1, 2) * sp.cos(q1) + R(2, 5) * sp.cos(q1 + q2),
        R(1, 2) * sp.sin(q1) + R(2, 5) * sp.sin(q1 + q2),
        0,
    ]
    point = tool_point(arm)
    assert all(sp.simplify(point[k] - expected[k]) == 0 for k in range(3))


def test_link_names_are_unique_and_not_the_base(tmp_path):
    data = with_link(1, name="upper")
    assert "'upper' is already a link's name" in load_error(tmp_path, data)
    data = with_link(0, name="base")
    data["frames"] = [{"name": "cam", "link": "base"}]
    assert "'base' is both the base frame O0 and the name of link 1" in load_error(tmp_path, data)
