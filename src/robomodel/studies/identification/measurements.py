"""Measured joint data for identification: reading the log and preparing q, q̇, q̈ and τ.

A log is a CSV file with a header row naming its columns: ``t`` (s), ``q1..qn`` (rad | m)
and ``tau1..taun`` (N·m | N), and optionally ``qd1..qdn`` and ``qdd1..qddn`` (rad/s,
rad/s² | m/s, m/s²), in any order; other columns are ignored with a warning.
:func:`read_measurements` checks it and says what is wrong in one line naming the file,
the column or row and the reason.

:func:`regressor_samples` turns the log into the samples the regressor is stacked over. Where the
velocities and accelerations are measured they are taken as they are. Where they are not,
they are derived from the positions, as identification practice does (Gautier, Khalil):

- ``q`` is low-pass filtered without phase shift: a Butterworth filter of ``order`` run
  forwards and backwards (``scipy.signal.butter`` + ``filtfilt``), cut-off ``cutoff`` in Hz,
  by default :data:`DEFAULT_CUTOFF_RATIO` times the sampling rate. The torques ``tau`` go
  through the same filter, so that the regressor (built from the filtered motion) and the
  torques see the same filter and the filter's small attenuation near the cut-off cancels.
- ``q̇`` and ``q̈`` are the fourth-order central differences of the filtered ``q``
  (five-point stencils). After the low-pass filter the signal holds no content near the
  Nyquist frequency, so these stencils are accurate to ``(ω h)⁴/30`` relative (a 5 Hz
  motion sampled at 1 kHz: 3e-8) and add no second filter whose cut-off would have to be
  tuned as a Savitzky–Golay derivative's window would.
- The first and last ``edge`` samples are dropped: there the filter's start-up transient
  and the stencils' missing neighbours spoil the derivatives. By default ``edge`` is
  :func:`default_edge`: four periods of the cut-off frequency plus the stencils' 2 samples
  (the start-up transient decays about tenfold per period: four leave about 1e-5 of q̇'s
  size, 1e-4 of q̈'s).

Filtering needs a constant sampling step (to 1 %); a log sampled irregularly must carry its
own ``qd`` and ``qdd`` columns.

Examples
--------
>>> import numpy as np
>>> t = np.arange(0.0, 2.0, 1e-3)
>>> q = np.stack([np.sin(2 * np.pi * t), np.cos(np.pi * t)], axis=1)
>>> data = measurements_from_arrays(t, q, np.zeros_like(q))
>>> prepared = regressor_samples(data)
>>> prepared.derived, prepared.cutoff, prepared.edge
(True, 20.0, 202)
>>> bool(np.allclose(prepared.qd[:, 0], 2 * np.pi * np.cos(2 * np.pi * prepared.t), atol=1e-3))
True
"""

from __future__ import annotations

import csv
import math
import re
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from robomodel.core.errors import Error

__all__ = [
    "DEFAULT_CUTOFF_RATIO",
    "MAX_ROWS",
    "MIN_ROWS",
    "Measurements",
    "MeasurementError",
    "Prepared",
    "default_edge",
    "measurements_from_arrays",
    "regressor_samples",
    "read_measurements",
]

DEFAULT_CUTOFF_RATIO = 0.02
"""The default cut-off of the low-pass filter as a fraction of the sampling rate (20 Hz at
1 kHz): well above an excitation trajectory's content (a few Hz) and low enough that the
twice-differentiated encoder noise stays small."""

MIN_ROWS = 10
"""The fewest samples a log may have."""

MAX_ROWS = 2_000_000
"""The most samples :func:`read_measurements` reads (33 min at 1 kHz; their regressor is
``rows × n × p`` doubles, 5 GB for a 6-axis arm): a longer log is refused, not held."""

_CHUNK = 65_536
"""Rows parsed into one block of floats while a log is read (the text is never all held)."""


class MeasurementError(Error, ValueError):
    """A log that cannot be used; the message is one line naming the file and the place."""


@dataclass(frozen=True)
class Measurements:
    """A log as read: every array has one row per sample.

    Attributes
    ----------
    t : numpy.ndarray, shape (N,)
        Strictly increasing times, s.
    q, tau : numpy.ndarray, shape (N, n)
        Joint positions (rad | m) and the drives' forces (N·m | N).
    qd, qdd : numpy.ndarray, shape (N, n), or None
        Measured velocities and accelerations, where the log has them.
    source : str
        The file (or a description), for messages.
    """

    t: np.ndarray
    q: np.ndarray
    tau: np.ndarray
    qd: np.ndarray | None = None
    qdd: np.ndarray | None = None
    source: str = "<arrays>"

    @property
    def n(self) -> int:
        """Number of joints."""
        return self.q.shape[1]

    @property
    def size(self) -> int:
        """Number of samples N."""
        return self.t.size


@dataclass(frozen=True)
class Prepared:
    """Samples ready for the regressor: all arrays (N', n) except ``t`` (N',).

    Attributes
    ----------
    t, q, qd, qdd, tau
        As :class:`Measurements`, filtered where ``cutoff`` is set, without the edges.
    derived : bool
        Whether ``qd``/``qdd`` were derived from ``q`` (else measured).
    cutoff : float or None
        The low-pass filter's cut-off, Hz; ``None`` when nothing was filtered.
    order : int
        The Butterworth filter's order (the response is squared by filtering twice).
    edge : int
        Samples dropped at each end.
    rate : float
        The sampling rate, Hz (the mean of the log's).
    source : str
    coulomb : numpy.ndarray or None
        ``sign(q̇)`` of the filtered motion through the same low-pass as τ (filtered logs
        only): the regressor's Coulomb columns, so that they match the filtered torques.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    derived: bool
    cutoff: float | None
    order: int
    edge: int
    rate: float
    source: str = "<arrays>"
    coulomb: np.ndarray | None = None

    @property
    def size(self) -> int:
        """Number of samples kept."""
        return self.t.size

    def describe(self) -> str:
        """One sentence on how the samples were prepared, for reports."""
        if self.cutoff is None:
            return (
                f"{self.size} samples at {self.rate:.4g} Hz, velocities and accelerations measured"
            )
        how = "derived by 4th-order central differences" if self.derived else "measured"
        return (
            f"{self.size} samples at {self.rate:.4g} Hz; q and tau low-pass filtered "
            f"(Butterworth order {self.order}, forwards and backwards, cut-off "
            f"{self.cutoff:.4g} Hz); velocities and accelerations {how}; {self.edge} samples "
            "dropped at each end"
        )


def _fail(source: str, where: str, reason: str) -> MeasurementError:
    return MeasurementError(f"{source}: {where}: {reason}")


def _least_cutoff(size: int, rate: float) -> float:
    """The lowest cut-off (Hz) that leaves :data:`MIN_ROWS` of ``size`` samples after the
    edges of :func:`default_edge` are dropped: ``size - 2 (4 rate / fc + 2) >= MIN_ROWS``."""
    room = size - MIN_ROWS - 4
    return 8.0 * rate / room if room > 0 else float("inf")


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _plain(name: str) -> str:
    """A header cell without the unit robomodel's own CSV files add: ``q1 [rad]`` → ``q1``
    (so a trajectory.csv of ``robomodel excite`` with measured forces added reads as a log)."""
    return re.sub(r"\s*\[[^\]]*\]\s*$", "", name.strip())


def _columns(source: str, header: list[str]) -> tuple[dict[str, int], int]:
    """Column name -> index of the columns used, and the joint count n."""
    names = [_plain(h) for h in header]
    if names and all(_is_number(name) for name in names):
        raise _fail(
            source,
            "row 1",
            "numbers, not a header: the first line must name the columns t, q1..qn, tau1..taun",
        )
    seen: dict[str, int] = {}
    for k, name in enumerate(names):
        if name in seen:
            raise _fail(
                source, f"column '{name}'", f"appears twice (columns {seen[name] + 1} and {k + 1})"
            )
        seen[name] = k
    if "t" not in seen:
        raise _fail(source, "column 't'", "missing (the header must name t, q1..qn, tau1..taun)")
    n = 0
    while f"q{n + 1}" in seen:
        n += 1
    if n == 0:
        raise _fail(source, "column 'q1'", "missing (the header must name t, q1..qn, tau1..taun)")
    return seen, n


def read_measurements(path: str | Path, dof: int | None = None) -> Measurements:
    """Read a log (CSV with a header row) of ``t, q1..qn, tau1..taun`` [, ``qd``, ``qdd``].

    Parameters
    ----------
    path
        The CSV file. Columns may come in any order; unknown ones are ignored (a
        ``UserWarning`` names them).
    dof
        The robot's joint count n, when known: the log must have exactly ``q1..qn``.

    Returns
    -------
    Measurements

    Raises
    ------
    MeasurementError
        One line naming the file, the column or row (1-based, the header is row 1) and the
        reason: a missing column, a value that is not a finite number, times that do not
        increase, fewer than :data:`MIN_ROWS` samples, a row of the wrong length.
    """
    source = str(path)
    try:
        with open(path, newline="", encoding="utf-8-sig") as f:
            rows = (r for r in csv.reader(f) if any(cell.strip() for cell in r))  # no blanks
            data, n, optional = _read_rows(source, rows, dof)
    except OSError as exc:
        raise MeasurementError(f"{source}: cannot read: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise MeasurementError(f"{source}: not a UTF-8 text file ({exc.reason})") from None
    except csv.Error as exc:
        raise MeasurementError(f"{source}: not a CSV file ({exc})") from None
    if len(data) < MIN_ROWS:
        raise _fail(source, f"{len(data)} rows", f"too few samples (at least {MIN_ROWS})")
    t = data[:, 0]
    steps = np.diff(t)
    if np.any(steps <= 0):
        r = int(np.argmax(steps <= 0)) + 3
        raise _fail(
            source,
            f"row {r}, column 't'",
            f"time does not increase ({t[r - 3]:g} then {t[r - 2]:g})",
        )
    q, tau = data[:, 1 : 1 + n], data[:, 1 + n : 1 + 2 * n]
    rest = data[:, 1 + 2 * n :]
    qd = qdd = None
    k = 0
    if "qd" in optional:
        qd, k = rest[:, :n], n
    if "qdd" in optional:
        qdd = rest[:, k : k + n]
    return Measurements(t=t, q=q, tau=tau, qd=qd, qdd=qdd, source=source)


def _read_rows(source: str, rows, dof: int | None) -> tuple[np.ndarray, int, dict]:
    """``(data, n, optional)``: the log's rows (an iterator, the header first) checked and
    parsed a block of floats at a time, columns ``t, q1..qn, tau1..taun`` then the
    ``optional`` ones (``{"qd": names, "qdd": names}`` where present), in that order."""
    header = next(rows, None)
    if header is None:
        raise MeasurementError(f"{source}: empty (expected a header row t, q1..qn, tau1..taun)")
    body = rows
    seen, n = _columns(source, header)
    if dof is not None and n != dof:
        where = f"column 'q{n + 1}'" if n < dof else f"column 'q{n}'"
        raise _fail(source, where, f"the robot has {dof} joints, the log has q1..q{n}")
    wanted = ["t", *(f"q{i}" for i in range(1, n + 1)), *(f"tau{i}" for i in range(1, n + 1))]
    for name in wanted:
        if name not in seen:
            raise _fail(source, f"column '{name}'", "missing")
    optional = {}
    for prefix in ("qd", "qdd"):
        names = [f"{prefix}{i}" for i in range(1, n + 1)]
        present = [c for c in names if c in seen]
        if present and len(present) < n:
            missing = next(c for c in names if c not in seen)
            raise _fail(
                source, f"column '{missing}'", f"missing ({prefix}1..{prefix}{n} come together)"
            )
        if present:
            optional[prefix] = names
    used = set(wanted) | {c for names in optional.values() for c in names}
    extra = [_plain(h) for h in header if _plain(h) not in used]
    if extra:
        warnings.warn(f"{source}: ignoring columns {', '.join(extra)}", UserWarning, stacklevel=2)
    columns = [seen[c] for c in wanted] + [seen[c] for names in optional.values() for c in names]
    labels = wanted + [c for names in optional.values() for c in names]
    blocks, block = [], np.empty((_CHUNK, len(columns)))
    r = 1
    for r, row in enumerate(body, start=2):
        if r - 1 > MAX_ROWS:
            raise _fail(
                source,
                f"row {r}",
                f"more than {MAX_ROWS} samples: too long a log to hold; keep one row in k "
                "(the fit decimates anyway) or a shorter stretch of it",
            )
        if (r - 2) % _CHUNK == 0 and r > 2:
            blocks.append(block)
            block = np.empty_like(block)
        if len(row) != len(header):
            raise _fail(source, f"row {r}", f"{len(row)} values for {len(header)} columns")
        for k, (c, label) in enumerate(zip(columns, labels, strict=True)):
            cell = row[c].strip()
            try:
                value = float(cell)
            except ValueError:
                raise _fail(
                    source, f"row {r}, column '{label}'", f"not a number: {cell!r}"
                ) from None
            if not math.isfinite(value):
                raise _fail(source, f"row {r}, column '{label}'", f"not a finite number: {cell!r}")
            block[(r - 2) % _CHUNK, k] = value
    rows_read = r - 1
    blocks.append(block[: rows_read - _CHUNK * len(blocks)])
    return np.concatenate(blocks), n, optional


def measurements_from_arrays(
    t: np.ndarray,
    q: np.ndarray,
    tau: np.ndarray,
    qd: np.ndarray | None = None,
    qdd: np.ndarray | None = None,
    *,
    source: str = "<arrays>",
) -> Measurements:
    """:class:`Measurements` from arrays (``t`` (N,), the others (N, n)), with the checks of
    :func:`read_measurements`.

    Raises
    ------
    MeasurementError
        Mismatched shapes, non-finite values, times that do not increase, too few samples.
    """
    t = np.asarray(t, dtype=float).reshape(-1)
    arrays = {}
    for name, x in (("q", q), ("tau", tau), ("qd", qd), ("qdd", qdd)):
        if x is None:
            arrays[name] = None
            continue
        a = np.asarray(x, dtype=float)
        a = a.reshape(-1, 1) if a.ndim == 1 else a
        if a.ndim != 2 or a.shape[0] != t.size:
            raise _fail(source, name, f"expected shape ({t.size}, n), got {np.shape(x)}")
        if not np.all(np.isfinite(a)):
            r = int(np.argmax(~np.all(np.isfinite(a), axis=1)))
            raise _fail(source, f"{name}, sample {r}", "not a finite number")
        arrays[name] = a
    n = arrays["q"].shape[1]
    for name, a in arrays.items():
        if a is not None and a.shape[1] != n:
            raise _fail(source, name, f"{a.shape[1]} joints, q has {n}")
    if t.size < MIN_ROWS:
        raise _fail(source, f"{t.size} samples", f"too few samples (at least {MIN_ROWS})")
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise _fail(source, "t", "times must be finite and strictly increasing")
    return Measurements(t=t, source=source, **arrays)


def default_edge(rate: float, cutoff: float) -> int:
    """Samples dropped at each end after filtering: four periods of the cut-off
    (``4 rate / cutoff``) plus the 2 the five-point stencils need."""
    return int(math.ceil(4.0 * rate / cutoff)) + 2


def _first(x: np.ndarray, h: float) -> np.ndarray:
    """Five-point first derivative along axis 0 (the two samples at each end: lower order)."""
    out = np.gradient(x, h, axis=0, edge_order=2)
    out[2:-2] = (-x[4:] + 8 * x[3:-1] - 8 * x[1:-3] + x[:-4]) / (12 * h)
    return out


def _second(x: np.ndarray, h: float) -> np.ndarray:
    """Five-point second derivative along axis 0 (ends: second order)."""
    out = np.gradient(np.gradient(x, h, axis=0, edge_order=2), h, axis=0, edge_order=2)
    out[2:-2] = (-x[4:] + 16 * x[3:-1] - 30 * x[2:-2] + 16 * x[1:-3] - x[:-4]) / (12 * h * h)
    return out


def regressor_samples(
    data: Measurements,
    *,
    cutoff: float | None = None,
    order: int = 4,
    edge: int | None = None,
    filter_measured: bool = False,
) -> Prepared:
    """The samples to identify from: measured rates as they are, or filtered and derived.

    Parameters
    ----------
    data
        The log.
    cutoff
        The low-pass filter's cut-off, Hz. Default: ``DEFAULT_CUTOFF_RATIO`` × the sampling
        rate when ``qd`` or ``qdd`` must be derived; with both measured nothing is filtered
        unless ``cutoff`` is given (or ``filter_measured``).
    order
        Order of the Butterworth filter (run twice: zero phase, the magnitude squared).
    edge
        Samples to drop at each end after filtering; default :func:`default_edge`.
    filter_measured
        Filter a log with measured ``qd`` and ``qdd`` too, at the default cut-off.

    Returns
    -------
    Prepared

    Raises
    ------
    MeasurementError
        The sampling is not uniform (to 1 %) where filtering is needed, the cut-off is not
        below the Nyquist frequency, or too few samples remain after the edges.
    """
    from scipy.signal import butter, filtfilt

    t = data.t
    steps = np.diff(t)
    h = float(np.mean(steps))
    rate = 1.0 / h
    measured = data.qd is not None and data.qdd is not None
    if (data.qd is None) != (data.qdd is None):
        warnings.warn(
            f"{data.source}: {'qd' if data.qd is not None else 'qdd'} columns without "
            f"{'qdd' if data.qd is not None else 'qd'}: both are derived from the filtered q",
            stacklevel=2,
        )
    if measured and cutoff is None and not filter_measured:
        return Prepared(
            t, data.q, data.qd, data.qdd, data.tau, False, None, order, 0, rate, data.source
        )
    if np.max(np.abs(steps - h)) > 0.01 * h:
        r = int(np.argmax(np.abs(steps - h))) + 3
        raise _fail(
            data.source,
            f"row {r}, column 't'",
            f"the sampling step changes ({steps[r - 3]:g} s against {h:g} s on average): filtering "
            "needs a constant step; give qd and qdd columns or resample the log",
        )
    fc = DEFAULT_CUTOFF_RATIO * rate if cutoff is None else float(cutoff)
    if not 0 < fc < 0.5 * rate:
        raise _fail(
            data.source,
            "cut-off",
            f"{fc:g} Hz must be positive and below the Nyquist frequency {0.5 * rate:g} Hz",
        )
    drop = default_edge(rate, fc) if edge is None else int(edge)
    if data.size - 2 * drop < MIN_ROWS:
        raise _fail(
            data.source,
            f"{data.size} rows",
            f"too few samples: {2 * drop} are dropped at the ends after filtering at {fc:g} Hz "
            f"and at least {MIN_ROWS} must remain: a log sampled faster (the robot's control "
            f"rate), a longer one, or a higher cutoff (at least "
            f"{_least_cutoff(data.size, rate):.3g} Hz for {data.size} samples at {rate:.4g} Hz)",
        )
    b, a = butter(order, fc / (0.5 * rate))
    pad = int(math.ceil(rate / fc))

    def smooth(x: np.ndarray) -> np.ndarray:
        # Padded by one period of the cut-off (odd extension): the transient starts smaller.
        return filtfilt(b, a, x, axis=0, padlen=min(pad, data.size - 1))

    q = smooth(data.q)
    qd = smooth(data.qd) if data.qd is not None else _first(q, h)
    qdd = smooth(data.qdd) if data.qdd is not None else _second(q, h)
    tau = smooth(data.tau)
    # Coulomb friction is a step at each reversal in τ, smoothed with it: the regressor's
    # sign(q̇) columns must see the same filter, over the same samples (parallel filtering).
    coulomb = smooth(np.sign(qd))
    keep = slice(drop, data.size - drop)
    return Prepared(
        t[keep],
        q[keep],
        qd[keep],
        qdd[keep],
        tau[keep],
        not measured,
        fc,
        order,
        drop,
        rate,
        data.source,
        coulomb[keep],
    )
