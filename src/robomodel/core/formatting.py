"""The one JSON encoder and the one number formatter of every file and report robomodel writes.

JSON is strict (RFC 8259): numpy arrays and scalars become lists and numbers, complex numbers
``[re, im]``, non-finite floats the strings ``"nan"``, ``"inf"``, ``"-inf"`` (a bare ``NaN`` is
not JSON, and other tools refuse it), sympy objects and paths their text.

Examples
--------
>>> import numpy as np
>>> to_json({"q": np.array([0.5, float("nan")]), "z": 1 + 2j}, indent=None)
'{"q": [0.5, "nan"], "z": [1.0, 2.0]}\\n'
>>> format_number(6000.0), format_number(1.23456e-7), format_number(0.0)
('6000', '1.235e-07', '0')
>>> format_number(3.14159265, digits=6)
'3.14159'
"""

from __future__ import annotations

import json
import math
from pathlib import PurePath
from typing import Any

import numpy as np

__all__ = ["format_number", "json_ready", "to_json"]


def json_ready(value: Any) -> Any:
    """``value`` with every container, numpy object and special number made plain JSON data."""
    if isinstance(value, dict):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    if isinstance(value, np.ndarray):
        return json_ready(value.tolist())
    if isinstance(value, np.generic):
        return json_ready(value.item())
    if isinstance(value, bool) or value is None or isinstance(value, (int, str)):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else str(value)
    if isinstance(value, complex):
        return [json_ready(value.real), json_ready(value.imag)]
    if isinstance(value, PurePath):
        return value.as_posix()
    try:
        import sympy as sp

        if isinstance(value, sp.Basic):
            if value.is_Integer:
                return int(value)
            if value.is_Number and value.is_real:
                return json_ready(float(value))
    except ImportError:  # pragma: no cover - sympy is a dependency
        pass
    return str(value)


def to_json(data: Any, *, indent: int | None = 2) -> str:
    """``data`` as strict JSON text, with a final newline."""
    return json.dumps(json_ready(data), indent=indent, allow_nan=False) + "\n"


def format_number(x: float, digits: int = 4) -> str:
    """A number for a table or a sentence: ``digits`` significant figures in ``[1e-3, 1e5)``,
    four in scientific notation outside it, ``"0"`` for zero, ``nan``/``inf`` as such."""
    x = float(x)
    if not math.isfinite(x):
        return str(x)
    if x == 0:
        return "0"
    if 1e-3 <= abs(x) < 1e5:
        return f"{x:.{digits}g}"
    return f"{x:.3e}"
