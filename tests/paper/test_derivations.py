"""A study's symbolic model kept for the next study (``robomodel.paper.derivations``): it comes
back exactly (every file printed from it the same, byte for byte), is not derived again, and
a damaged file or another robot's model is derived again."""

from __future__ import annotations

import io
import pickle

import pytest
import sympy as sp

from robomodel.description.robot_file import load_robot
from robomodel.paper import derivations
from robomodel.paper.derivations import derivation_file, derived_model
from robomodel.paper.printed import PAPER_FORCES
from robomodel.paper.study_report import equations_markdown
from robomodel.symbolic.lagrange import SymbolicModel
from robomodel.symbolic.printing import model_to_dict, render
from robomodel.symbolic.reductions import closed_forms


@pytest.fixture
def own_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("ROBOMODEL_CACHE_DIR", str(tmp_path / "cache"))
    return tmp_path / "cache"


def printed(model: SymbolicModel) -> list:
    """What a study of the paper's case writes from the model."""
    forces = list(PAPER_FORCES)
    forms = closed_forms(model, forces)
    return [
        equations_markdown(model, forms, "Q = paper"),
        render(model, "latex", forces=forces),
        render(model, "mathematica", forces=forces),
        model_to_dict(model, forces),
        [sp.srepr(f) for f in forms],
    ]


def refuse_to_derive(*args, **kwargs):
    raise AssertionError("derived again")


def test_a_kept_model_comes_back_exactly_and_prints_the_same(own_cache, mp5_symbolic):
    robot = mp5_symbolic.robot
    model, keep = derived_model(robot, lambda r: mp5_symbolic)  # the session's, derived once
    assert model is mp5_symbolic and not derivation_file(robot).exists()
    before = printed(model)
    assert keep() is True and derivation_file(robot).parent == own_cache / "derivations"

    again, keep_again = derived_model(load_robot("mp5"), refuse_to_derive)
    assert again is not model and again.simplify == model.simplify == "fourier"
    assert sp.srepr(again.M) == sp.srepr(model.M) and sp.srepr(again.C) == sp.srepr(model.C)
    assert printed(again) == before
    assert keep_again() is False  # nothing new to write


def test_plain_pickling_would_change_the_printed_form():
    # why derivations.py pickles expressions to be rebuilt unevaluated
    x, y = sp.symbols("x y")
    kept = sp.Mul(sp.Rational(3, 20), x + y, evaluate=False)  # 3*(x + y)/20, as printed
    assert str(pickle.loads(pickle.dumps(kept))) == "3*x/20 + 3*y/20"
    buffer = io.BytesIO()
    derivations._Pickler(buffer, protocol=pickle.HIGHEST_PROTOCOL).dump(kept)
    back = pickle.loads(buffer.getvalue())
    assert str(back) == "3*(x + y)/20" and derivations._same(back, kept)
    assert not derivations._same(pickle.loads(pickle.dumps(kept)), kept)


def test_a_damaged_file_or_another_robots_model_is_derived_again(own_cache):
    robot = load_robot("pendulum2")
    model, keep = derived_model(robot)
    assert keep() is True
    path = derivation_file(robot)
    good = path.read_bytes()

    path.write_bytes(good[:-7])  # truncated: its hash no longer matches
    again, _ = derived_model(robot)
    assert again.robot == robot.resolved() and sp.srepr(again.M) == sp.srepr(model.M)

    other = load_robot("mp5")  # a model of pendulum2 where mp5's should be: not handed out
    derivation_file(other).write_bytes(good)
    assert derived_model(other, lambda r: "derived again")[0] == "derived again"
