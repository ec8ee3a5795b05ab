"""Results within double precision, or refused in one line.

A robot's numbers obey the magnitude rule (:data:`robomodel.description.validation.LARGEST`:
|x| ≤ 1e60, and 0 or ≥ 1e-60), and so does a state given on the command line; a model's
products of such numbers can still leave double precision (M⁻¹ of a nearly singular M, a
folded constant of 10³⁶¹). Where that happens the answer is not a NaN or an inf printed with
exit status 0, nor numpy's ``RuntimeWarning``: it is a :class:`PrecisionError`, one line
naming the quantity. Compute under :func:`quiet` (numpy says nothing) and pass what is to
be shown through :func:`finite_or_refused`.

Examples
--------
>>> import numpy as np
>>> finite_or_refused({"M": np.eye(2), "g": np.zeros(2)}, "dynamics")["g"].tolist()
[0.0, 0.0]
>>> try:
...     finite_or_refused({"qdd": np.array([1.0, np.inf])}, "dynamics")
... except PrecisionError as exc:
...     print(exc)  # doctest: +NORMALIZE_WHITESPACE
dynamics: qdd is infinite: the numbers are too large (or too small) for double precision:
products overflow double precision; give smaller values (the robot's or the state's)
>>> exact_to_double(10**400, 10**300)
1e+100
"""

from __future__ import annotations

import contextlib
import math
import re
import warnings
from collections.abc import Iterator, Mapping
from typing import Any

import numpy as np

from robomodel.core.errors import Error

__all__ = [
    "FLOATING_WARNING",
    "PrecisionError",
    "TOO_LARGE",
    "exact_to_double",
    "finite_or_refused",
    "floating_point_refused",
    "quiet",
]

TOO_LARGE = "products overflow double precision"
"""The reason every refusal of this module gives (and the magnitude rule's own words)."""


FLOATING_WARNING = r"(overflow|invalid value|divide by zero) encountered"
"""The start of numpy's floating-point ``RuntimeWarning``s (an inf or a NaN was made)."""


_HAPPENED = {
    "overflow": "a result passed 1.8e308",
    "invalid value": "a result was undefined: inf - inf, 0 * inf",
    "divide by zero": "a division by zero",
}


class PrecisionError(Error, ValueError):
    """A result beyond double precision (1.8e308), or undefined there (NaN): the inputs are
    too large, or too small, for the model's products; a user's mistake, shown in one line."""


@contextlib.contextmanager
def quiet() -> Iterator[None]:
    """numpy's floating-point warnings off (overflow, invalid value, divide by zero,
    underflow): a result that left double precision is found by :func:`finite_or_refused`
    and said in one line, never as a ``RuntimeWarning``."""
    with np.errstate(all="ignore"):
        yield


@contextlib.contextmanager
def floating_point_refused(what: str) -> Iterator[None]:
    """Run the block with numpy's floating-point warnings (:data:`FLOATING_WARNING`) as
    errors, each turned into a :class:`PrecisionError`: a computation that makes an inf
    or a NaN stops there and says so in one line, naming ``what`` ran it (a command),
    instead of printing ``RuntimeWarning: overflow encountered in multiply`` and going on.
    Code that expects such values computes under :func:`quiet`, which this leaves alone.
    """
    with warnings.catch_warnings():
        warnings.filterwarnings("error", message=FLOATING_WARNING, category=RuntimeWarning)
        try:
            yield
        except RuntimeWarning as exc:
            found = re.match(FLOATING_WARNING, str(exc))
            if found is None:
                raise
            raise PrecisionError(
                f"{what}: the numbers are too large (or too small) for double precision: "
                f"{TOO_LARGE} ({_HAPPENED[found.group(1)]}); give smaller values (the "
                "robot's, the state's or the options')"
            ) from None


def _kind(value: np.ndarray) -> str | None:
    """``"infinite"``, ``"undefined (NaN)"`` or None where every entry is finite."""
    if np.isnan(value).any():
        return "undefined (NaN)"
    if np.isinf(value).any():
        return "infinite"
    return None


def finite_or_refused(
    values: Mapping[str, Any] | Any, what: str, *, argument: str | None = None
) -> Any:
    """``values`` unchanged where every number in them is finite, else a
    :class:`PrecisionError` naming the first quantity that is not.

    Parameters
    ----------
    values
        One array (any shape, any numbers numpy reads) or a mapping from the quantity's
        name (``"M"``, ``"qdd"``, ``"frame A_03"``) to one; entries that hold no numbers
        (text) are skipped.
    what
        What computed them (``"dynamics"``, ``"fk"``): the message starts with it.
    argument
        The library argument to blame, where one is (shown as the command line's option).

    Returns
    -------
    The same ``values``.

    Raises
    ------
    PrecisionError
        A NaN or an infinity in one of them.
    """
    items = values.items() if isinstance(values, Mapping) else [("the result", values)]
    for name, value in items:
        try:
            array = np.asarray(value, dtype=float)
        except (TypeError, ValueError):  # text, names: nothing to check
            continue
        kind = _kind(array)
        if kind is not None:
            raise PrecisionError(
                f"{what}: {name} is {kind}: the numbers are too large (or too small) for "
                f"double precision: {TOO_LARGE}; give smaller values (the robot's or the "
                "state's)",
                argument=argument,
            )
    return values


def exact_to_double(p: int, q: int = 1, what: str = "a constant of the model") -> float:
    """The exact rational ``p / q`` as the nearest double (Python's correctly rounded int
    division; ``float(p)`` fails beyond 1.8e308 even where ``p / q`` is small).

    Raises
    ------
    PrecisionError
        The quotient itself is beyond double precision.
    """
    try:
        value = p / q
    except OverflowError:
        value = math.inf
    if not math.isfinite(value):
        digits = len(str(abs(p))) - len(str(q))
        raise PrecisionError(
            f"{what} (about 1e{digits}) is beyond double precision: the robot's numbers are "
            f"too large; {TOO_LARGE}"
        )
    return value
