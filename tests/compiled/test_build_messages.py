"""What a failed build says (issue 25.7): never an empty reason, never ``robomodel:`` twice."""

from __future__ import annotations

import pytest
from robots import random_robot

from robomodel.compiled import kernel_cache as build
from robomodel.compiled import model as compiled
from robomodel.compiled.model import compile_model


def test_a_compiler_that_fails_silently_still_gives_a_reason(monkeypatch, tmp_path):
    monkeypatch.setattr(build, "compiler", lambda: ["false"])  # exit 1, prints nothing
    with pytest.raises(build.BuildError) as caught:
        build.build_module("_robomodel_silent", "int x;\n", directory=tmp_path)
    message = str(caught.value)
    assert message.strip().endswith("?)") and "printed nothing (exit status 1" in message
    assert "\n" not in message


def test_a_compiler_error_leads_with_its_first_error_line(monkeypatch, tmp_path):
    source = "int main(void) { return undefined_name; }\n"
    with pytest.raises(build.BuildError) as caught:
        build.build_module("_robomodel_broken", source, directory=tmp_path)
    first = str(caught.value).splitlines()[0]
    assert first.startswith("the C compiler ") and "undefined_name" in first, first


def test_the_fallback_warning_is_one_line_without_a_second_prefix(monkeypatch, tmp_path):
    monkeypatch.setenv(build.CACHE_ENV, str(tmp_path))
    monkeypatch.setattr(build, "compiler", lambda: ["false"])
    monkeypatch.setattr(compiled, "_warned", False)
    with pytest.warns(RuntimeWarning) as caught:
        model = compile_model(random_robot(3, 2), cache=False, progress=False)
    assert model.backend == "python"
    text = str(caught[0].message)
    assert not text.startswith("robomodel:") and "\n" not in text
    assert "printed nothing" in text and "slower Python kernels" in text
