"""Truncated multivariate power series: Taylor expansion by arithmetic.

A :class:`Series` is a polynomial in ``n`` variables truncated at total degree ``order``,
with real or complex coefficients. Adding, multiplying, dividing and applying ``sin``,
``cos``, ``exp``, ``log``, ``sqrt`` or powers to series gives exactly the Taylor polynomial
of the result up to that degree. So any function written with ordinary arithmetic — a
lambdified sympy expression, an inertia matrix solved by elimination — evaluated on series
arguments returns its own Taylor expansion, with no symbolic differentiation. This is what
the normal-form solver (:mod:`robomodel.analytic.normal_form`) and the Taylor series in time
(:mod:`robomodel.analytic.time_series`) are built on.

Coefficients are stored densely in graded order (all monomials of degree 0, then 1, …), so
truncating to a lower degree is taking a prefix. Products use a precomputed table of index
pairs sorted by the degree of the product.

Examples
--------
>>> alg = Algebra(2, 4)
>>> x, y = alg.variables([0.0, 0.0])
>>> s = sin(x + y) * exp(x)
>>> round(float(s.coefficient((1, 1)).real), 12)  # d²/dx dy at 0 is 1
1.0
>>> round(float(cos(x).coefficient((4, 0)).real), 12)  # x⁴/24
0.041666666667
"""

from __future__ import annotations

import cmath
import math
from collections.abc import Iterable, Sequence
from functools import lru_cache
from typing import Any

import numpy as np

__all__ = [
    "Algebra",
    "Series",
    "sin",
    "cos",
    "tan",
    "exp",
    "log",
    "sqrt",
    "atan",
    "NAMESPACE",
]


class Algebra:
    """Monomial tables for series in ``nvars`` variables up to total degree ``order``.

    Parameters
    ----------
    nvars : int
        Number of variables (≥ 1).
    order : int
        Highest total degree kept (≥ 0).
    """

    def __init__(self, nvars: int, order: int) -> None:
        if nvars < 1 or order < 0:
            raise ValueError(f"need nvars >= 1 and order >= 0, not {nvars}, {order}")
        self.nvars = int(nvars)
        self.order = int(order)
        tables = _tables(self.nvars, self.order)
        self.exponents: np.ndarray = tables[0]  # (M, n) int
        self.degrees: np.ndarray = tables[1]  # (M,)
        self.sizes: np.ndarray = tables[2]  # sizes[d] = number of monomials of degree <= d
        self._pairs = tables[3]  # I, J, K sorted by degree of K
        self._pair_ends = tables[4]  # pairs with product degree <= d: [:ends[d]]
        self._index = {tuple(e): i for i, e in enumerate(self.exponents.tolist())}
        self._derivative = tables[5]  # per variable: (source index, target index, factor)

    @property
    def size(self) -> int:
        """Number of monomials of degree ≤ ``order``."""
        return int(self.sizes[-1])

    def index(self, exponent: Sequence[int]) -> int:
        """Position of the monomial with this exponent tuple."""
        try:
            return self._index[tuple(int(e) for e in exponent)]
        except KeyError:
            raise ValueError(f"no monomial {tuple(exponent)} up to degree {self.order}") from None

    def constant(self, value: complex, order: int | None = None) -> Series:
        """The constant series ``value``."""
        order = self.order if order is None else order
        c = np.zeros(int(self.sizes[order]), dtype=np.result_type(type(value), float))
        c[0] = value
        return Series(self, c, order)

    def variable(self, i: int, value: complex = 0.0, order: int | None = None) -> Series:
        """The series ``value + z_i``."""
        s = self.constant(value, order)
        if s.order >= 1:
            s.coeffs[1 + i] = 1.0  # degree-1 monomials come in variable order
        return s

    def variables(self, values: Sequence[complex] | None = None) -> list[Series]:
        """``[values[0] + z_0, values[1] + z_1, ...]``."""
        values = [0.0] * self.nvars if values is None else list(values)
        return [self.variable(i, v) for i, v in enumerate(values)]

    def from_coefficients(self, coeffs: np.ndarray, order: int | None = None) -> Series:
        """A series from its coefficient vector (graded order, length ``sizes[order]``)."""
        order = self.order if order is None else order
        coeffs = np.asarray(coeffs)
        if coeffs.shape != (int(self.sizes[order]),):
            raise ValueError(f"expected {int(self.sizes[order])} coefficients, got {coeffs.shape}")
        return Series(self, coeffs.copy(), order)

    def monomials(self, points: np.ndarray, order: int | None = None) -> np.ndarray:
        """Every monomial evaluated at ``points`` (shape (..., nvars)) -> (..., M)."""
        order = self.order if order is None else order
        points = np.asarray(points)
        m = int(self.sizes[order])
        pw = points[..., None, :] ** np.arange(order + 1)[:, None]  # (..., order+1, n)
        out = np.ones(points.shape[:-1] + (m,), dtype=np.result_type(points, float))
        for i in range(self.nvars):
            out = out * pw[..., self.exponents[:m, i], i]
        return out

    def multiply(self, a: np.ndarray, b: np.ndarray, order: int) -> np.ndarray:
        """Coefficients of the product of two coefficient vectors, truncated at ``order``."""
        i, j, k = self._pairs
        end = int(self._pair_ends[order])
        i, j, k = i[:end], j[:end], k[:end]
        prod = a[i] * b[j]
        m = int(self.sizes[order])
        if np.iscomplexobj(prod):
            return np.bincount(k, prod.real, m) + 1j * np.bincount(k, prod.imag, m)
        return np.bincount(k, prod, m)

    def derivative(self, c: np.ndarray, i: int, order: int) -> np.ndarray:
        """Coefficients of ∂/∂z_i of a series of ``order`` (result has ``order - 1``)."""
        if order == 0:
            return np.zeros(1, dtype=c.dtype)
        src, dst, factor = self._derivative[i]
        m = int(self.sizes[order - 1])
        keep = dst < m
        out = np.zeros(m, dtype=np.result_type(c, float))
        out[dst[keep]] = c[src[keep]] * factor[keep]
        return out

    def __repr__(self) -> str:
        return f"Algebra(nvars={self.nvars}, order={self.order}, size={self.size})"


@lru_cache(maxsize=16)
def _tables(n: int, order: int):
    exps = [np.zeros((1, n), dtype=np.int64)]
    for d in range(1, order + 1):
        prev = exps[-1]
        # Degree-d monomials: add one to each variable at or after the last raised one,
        # which lists every exponent exactly once.
        rows = []
        last = np.array([_last_nonzero(r) for r in prev]) if d > 1 else np.zeros(1, int)
        for r, start in zip(prev, last, strict=True):
            for v in range(start, n):
                e = r.copy()
                e[v] += 1
                rows.append(e)
        exps.append(np.array(rows, dtype=np.int64))
    exponents = np.concatenate(exps)
    # Order each degree block lexicographically, largest power of variable 0 first.
    degrees = exponents.sum(axis=1)
    keys = np.lexsort(tuple(-exponents[:, v] for v in reversed(range(n))) + (degrees,))
    exponents, degrees = exponents[keys], degrees[keys]
    sizes = np.array([np.count_nonzero(degrees <= d) for d in range(order + 1)])
    base = order + 1
    codes = exponents @ (base ** np.arange(n, dtype=np.int64))
    lookup = np.argsort(codes)
    sorted_codes = codes[lookup]

    def find(c: np.ndarray) -> np.ndarray:
        return lookup[np.searchsorted(sorted_codes, c)]

    ii, jj = [], []
    for da in range(order + 1):
        rows = np.arange(int(sizes[da - 1]) if da else 0, int(sizes[da]))
        cols = np.arange(int(sizes[order - da]))
        ii.append(np.repeat(rows, cols.size))
        jj.append(np.tile(cols, rows.size))
    i = np.concatenate(ii)
    j = np.concatenate(jj)
    k = find(codes[i] + codes[j])
    by_degree = np.argsort(degrees[k], kind="stable")
    i, j, k = i[by_degree], j[by_degree], k[by_degree]
    ends = np.searchsorted(degrees[k], np.arange(order + 1), side="right")
    deriv = []
    for v in range(n):
        src = np.flatnonzero(exponents[:, v] > 0)
        lowered = exponents[src].copy()
        lowered[:, v] -= 1
        dst = find(lowered @ (base ** np.arange(n, dtype=np.int64)))
        deriv.append((src, dst, exponents[src, v].astype(float)))
    return exponents, degrees, sizes, (i, j, k), ends, deriv


def _last_nonzero(row: np.ndarray) -> int:
    nz = np.flatnonzero(row)
    return int(nz[-1]) if nz.size else 0


class Series:
    """A truncated power series: coefficients ``coeffs`` over ``algebra`` up to ``order``.

    Supports ``+ - * /`` and ``**`` with series and numbers, and the functions of this
    module. The order of a result is the lower of its operands' orders.
    """

    __array_priority__ = 100.0  # numpy scalars defer to Series' operators
    __array_ufunc__ = None  # and so do numpy arrays (a 0-d array acts as a number)

    def __init__(self, algebra: Algebra, coeffs: np.ndarray, order: int) -> None:
        self.algebra = algebra
        self.coeffs = coeffs
        self.order = int(order)

    # -- structure --------------------------------------------------------------------
    @property
    def value(self) -> complex:
        """The constant term."""
        return self.coeffs[0]

    def coefficient(self, exponent: Sequence[int]) -> complex:
        """The coefficient of one monomial (0 beyond the truncation)."""
        i = self.algebra.index(exponent)
        return self.coeffs[i] if i < self.coeffs.size else 0.0

    def truncate(self, order: int) -> Series:
        """The same series cut at a lower ``order``."""
        order = min(order, self.order)
        return Series(self.algebra, self.coeffs[: int(self.algebra.sizes[order])].copy(), order)

    def degree_part(self, k: int) -> np.ndarray:
        """Coefficients of the degree-``k`` monomials (a copy)."""
        s = self.algebra.sizes
        lo = int(s[k - 1]) if k else 0
        return self.coeffs[lo : int(s[k])].copy()

    def derivative(self, i: int) -> Series:
        """∂/∂z_i, one order lower."""
        order = max(self.order - 1, 0)
        return Series(self.algebra, self.algebra.derivative(self.coeffs, i, self.order), order)

    def __call__(self, points: np.ndarray) -> np.ndarray:
        """The polynomial evaluated at ``points`` (shape (..., nvars))."""
        return self.algebra.monomials(points, self.order) @ self.coeffs

    def nilpotent(self) -> Series:
        """The series without its constant term."""
        c = self.coeffs.copy()
        c[0] = 0
        return Series(self.algebra, c, self.order)

    # -- arithmetic -------------------------------------------------------------------
    def _coerce(self, other: Any) -> Series | None:
        if isinstance(other, Series):
            if other.algebra is not self.algebra:
                raise ValueError("series from different algebras")
            return other
        if isinstance(other, (int, float, complex, np.number)):
            return None
        return NotImplemented  # type: ignore[return-value]

    def _binary_add(self, other: Any, sign: float) -> Series:
        other = _scalar(other)
        o = self._coerce(other)
        if o is NotImplemented:
            return NotImplemented
        if o is None:
            c = self.coeffs.astype(np.result_type(self.coeffs, type(other)), copy=True)
            c[0] += sign * other
            return Series(self.algebra, c, self.order)
        order = min(self.order, o.order)
        m = int(self.algebra.sizes[order])
        return Series(self.algebra, self.coeffs[:m] + sign * o.coeffs[:m], order)

    def __add__(self, other: Any) -> Series:
        return self._binary_add(other, 1.0)

    __radd__ = __add__

    def __sub__(self, other: Any) -> Series:
        return self._binary_add(other, -1.0)

    def __rsub__(self, other: Any) -> Series:
        return -self + other

    def __neg__(self) -> Series:
        return Series(self.algebra, -self.coeffs, self.order)

    def __pos__(self) -> Series:
        return self

    def __mul__(self, other: Any) -> Series:
        other = _scalar(other)
        o = self._coerce(other)
        if o is NotImplemented:
            return NotImplemented
        if o is None:
            return Series(self.algebra, self.coeffs * other, self.order)
        order = min(self.order, o.order)
        m = int(self.algebra.sizes[order])
        a, b = self.coeffs[:m], o.coeffs[:m]
        # A constant factor needs no convolution.
        if not np.any(a[1:]):
            return Series(self.algebra, a[0] * b, order)
        if not np.any(b[1:]):
            return Series(self.algebra, b[0] * a, order)
        return Series(self.algebra, self.algebra.multiply(a, b, order), order)

    __rmul__ = __mul__

    def __truediv__(self, other: Any) -> Series:
        other = _scalar(other)
        o = self._coerce(other)
        if o is NotImplemented:
            return NotImplemented
        if o is None:
            return Series(self.algebra, self.coeffs / other, self.order)
        return self * reciprocal(o)

    def __rtruediv__(self, other: Any) -> Series:
        return reciprocal(self) * other

    def __pow__(self, p: Any) -> Series:
        if isinstance(p, Series):
            return exp(log(self) * p)
        if float(p).is_integer() and p >= 0:
            return _integer_power(self, int(p))
        if float(p).is_integer():
            return reciprocal(_integer_power(self, -int(p)))
        _real_domain(self, f"power {p}")
        t = _power_coefficients(complex(self.value), float(p), self.order)
        return _apply(self, [_real_if(c, self.coeffs) for c in t])

    def __repr__(self) -> str:
        nz = np.count_nonzero(self.coeffs)
        return f"Series(value={self.value!r}, order={self.order}, nonzero={nz})"


def _scalar(x: Any) -> Any:
    return x.item() if isinstance(x, np.ndarray) and x.ndim == 0 else x


def _real_domain(s: Series, what: str) -> None:
    """A real series with a negative constant term has no real sqrt/log/fractional power."""
    if not np.iscomplexobj(s.coeffs) and s.coeffs[0] < 0:
        raise ValueError(
            f"{what} of a real series with negative constant term {s.coeffs[0]:g}; "
            "use complex coefficients for the complex branch"
        )


def _integer_power(s: Series, p: int) -> Series:
    result = s.algebra.constant(1.0, s.order)
    base = s
    while p:
        if p & 1:
            result = result * base
        p >>= 1
        if p:
            base = base * base
    return result


def _apply(s: Series, taylor: Sequence[complex]) -> Series:
    """Σ taylor[k] u^k with u = s − s(0), by Horner's rule (u is nilpotent)."""
    u = s.nilpotent()
    result = s.algebra.constant(taylor[-1], s.order)
    for c in reversed(taylor[:-1]):
        result = result * u + c
    return result


def _real_if(x: complex, like: Any) -> complex:
    return x if np.iscomplexobj(like) else x.real


def _power_coefficients(a0: complex, p: float, order: int) -> list[complex]:
    if a0 == 0:
        raise ZeroDivisionError("power of a series with zero constant term")
    out, c = [], 1.0 + 0j
    for k in range(order + 1):
        out.append(c * a0 ** (p - k))
        c *= (p - k) / (k + 1)
    return out


def reciprocal(s: Series) -> Series:
    """``1 / s`` (the constant term must not be 0)."""
    a0 = s.value
    if a0 == 0:
        raise ZeroDivisionError("1/series with zero constant term")
    return _apply(s, [(-1) ** k / a0 ** (k + 1) for k in range(s.order + 1)])


def _series_or(fn_series, fn_number):
    def fn(x: Any) -> Any:
        if isinstance(x, Series):
            return fn_series(x)
        return fn_number(x)

    fn.__name__ = fn_number.__name__
    return fn


def _sine(s: Series, shift: int) -> Series:
    """sin (shift 0) or cos (shift 1): the derivatives of sin cycle through
    sin, cos, −sin, −cos, and those of cos are the same cycle one step on."""
    a0 = complex(s.value)
    cyc = (cmath.sin(a0), cmath.cos(a0), -cmath.sin(a0), -cmath.cos(a0))
    t = [_real_if(cyc[(k + shift) % 4] / math.factorial(k), s.coeffs) for k in range(s.order + 1)]
    return _apply(s, t)


def _sin(s: Series) -> Series:
    return _sine(s, 0)


def _cos(s: Series) -> Series:
    return _sine(s, 1)


def _exp(s: Series) -> Series:
    e = cmath.exp(complex(s.value))
    return _apply(s, [_real_if(e / math.factorial(k), s.coeffs) for k in range(s.order + 1)])


def _log(s: Series) -> Series:
    _real_domain(s, "log")
    a0 = complex(s.value)
    if a0 == 0:
        raise ZeroDivisionError("log of a series with zero constant term")
    t = [cmath.log(a0)] + [(-1) ** (k + 1) / (k * a0**k) for k in range(1, s.order + 1)]
    return _apply(s, [_real_if(c, s.coeffs) for c in t])


def _sqrt(s: Series) -> Series:
    _real_domain(s, "sqrt")
    t = _power_coefficients(complex(s.value), 0.5, s.order)
    return _apply(s, [_real_if(c, s.coeffs) for c in t])


def _atan(s: Series) -> Series:
    # atan' = 1/(1 + s²); integrate the nilpotent part term by term is not available for
    # multivariate series, so use atan(a0 + u) = atan(a0) + atan(u / (1 + a0 (a0 + u))).
    a0 = s.value
    u = s.nilpotent()
    w = u / (1 + a0 * s)
    odd = [0.0] + [((-1) ** ((k - 1) // 2) / k if k % 2 else 0.0) for k in range(1, s.order + 1)]
    r = _apply(w, odd)
    return r + (cmath.atan(a0) if np.iscomplexobj(s.coeffs) else math.atan(a0))


sin = _series_or(_sin, np.sin)
cos = _series_or(_cos, np.cos)
exp = _series_or(_exp, np.exp)
log = _series_or(_log, np.log)
sqrt = _series_or(_sqrt, np.sqrt)
atan = _series_or(_atan, np.arctan)


def tan(x: Any) -> Any:
    """``sin x / cos x``, for series and numbers."""
    return sin(x) / cos(x) if isinstance(x, Series) else np.tan(x)


NAMESPACE: dict[str, Any] = {
    "sin": sin,
    "cos": cos,
    "tan": tan,
    "exp": exp,
    "log": log,
    "sqrt": sqrt,
    "atan": atan,
    "pi": math.pi,
    "E": math.e,
}
"""Functions for :func:`sympy.lambdify` (``modules=[NAMESPACE]``) that accept series."""


def solve_linear(a: Sequence[Sequence[Any]], b: Sequence[Any]) -> list[Any]:
    """Solve ``a x = b`` by Gaussian elimination on any numbers or series.

    Pivots are chosen by the magnitude of the constant terms. For a mass matrix (symmetric
    positive definite) this is always safe.

    Parameters
    ----------
    a : n x n nested sequence
    b : n sequence

    Returns
    -------
    list of n entries of the same kind as the inputs.
    """
    n = len(b)
    rows = [list(r) + [b[i]] for i, r in enumerate(a)]

    def size(x: Any) -> float:
        return abs(x.value) if isinstance(x, Series) else abs(x)

    for col in range(n):
        piv = max(range(col, n), key=lambda r: size(rows[r][col]))
        if size(rows[piv][col]) == 0:
            raise ZeroDivisionError("singular matrix in solve_linear")
        rows[col], rows[piv] = rows[piv], rows[col]
        inv = 1 / rows[col][col]
        for r in range(col + 1, n):
            f = rows[r][col]
            if (
                isinstance(f, Series)
                and not np.any(f.coeffs)
                or (not isinstance(f, Series) and f == 0)
            ):
                continue
            f = f * inv
            for c in range(col, n + 1):
                rows[r][c] = rows[r][c] - f * rows[col][c]
    x: list[Any] = [0] * n
    for i in reversed(range(n)):
        acc = rows[i][n]
        for c in range(i + 1, n):
            acc = acc - rows[i][c] * x[c]
        x[i] = acc / rows[i][i]
    return x


def series_vector(values: Iterable[Any], algebra: Algebra, order: int) -> list[Series]:
    """Numbers or series -> series of the given order (numbers become constants)."""
    out = []
    for v in values:
        out.append(v.truncate(order) if isinstance(v, Series) else algebra.constant(v, order))
    return out
