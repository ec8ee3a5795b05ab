"""What a build of kernels says on stderr while it runs, and how long it will roughly take.

A first build takes seconds (deriving the model, generating C, the C compiler), so it is
never silent:

* on a terminal (or asked with ``progress=True``) every stage is a line, the first with a
  rough estimate of the whole build;
* where stderr is not a terminal (a log, a pipe, a batch job) and nothing was asked
  (``progress=None``), one line when the build starts (with the estimate) and one when it
  ends;
* ``progress=False`` says nothing.

Everything goes to stderr: stdout (``--json``) stays clean. A model loaded from the cache
says nothing.

The estimate is the last build of a robot with as many joints that this cache recorded
(derivation and compiler), else a rough figure per number of joints measured on one core
(:data:`TYPICAL_SECONDS`); the runtime's build, once per version, runs beside it.

Examples
--------
>>> say = BuildProgress(False)
>>> say.stage("nothing is printed")
>>> rough_seconds(6, history=[]) == TYPICAL_SECONDS[6]
True
"""

from __future__ import annotations

import sys
from collections.abc import Iterable, Mapping

__all__ = ["TYPICAL_SECONDS", "BuildProgress", "rough_seconds"]

# A first build (derive, generate, compile), s, by joints: measured with
# benchmarks/bench_first_use.py on a loaded 2-core machine, rounded up.
TYPICAL_SECONDS = {1: 1.0, 2: 1.0, 3: 1.5, 4: 2.0, 5: 3.0, 6: 5.0, 7: 8.0}


def rough_seconds(dof: int, history: Iterable[Mapping]) -> float:
    """A rough duration of a first build of a robot with ``dof`` joints, s.

    Parameters
    ----------
    dof
        The robot's number of joints.
    history
        What the cache recorded of earlier builds (:func:`kernel_cache.cache_entries`):
        the last one with ``dof`` joints that recorded its ``derive_seconds`` and
        ``seconds`` (the compiler's) gives the estimate.
    """
    seen = [
        (float(e.get("built_at", 0.0)), float(e["derive_seconds"]) + float(e["seconds"]))
        for e in history
        if e.get("dof") == dof
        and all(isinstance(e.get(k), int | float) for k in ("derive_seconds", "seconds"))
    ]
    if seen:
        return max(seen)[1]
    return TYPICAL_SECONDS.get(dof, 1.5 * dof)


class BuildProgress:
    """The lines of one build on stderr (see the module's text for when each is said).

    Parameters
    ----------
    progress
        ``True``: every stage; ``None``: every stage on a terminal, else the start and the
        end; ``False``: nothing.
    """

    def __init__(self, progress: bool | None) -> None:
        terminal = progress is None and _terminal()
        self.stages = progress is True or terminal
        self.ends = self.stages or progress is None

    def stage(self, message: str) -> None:
        """A step of the build (said on a terminal, or when asked)."""
        if self.stages:
            _say(message)

    def start(self, message: str) -> None:
        """The build starts (said unless ``progress=False``)."""
        if self.ends:
            _say(message)

    def end(self, message: str) -> None:
        """The build is done (said unless ``progress=False``)."""
        if self.ends:
            _say(message)


def _terminal() -> bool:
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):  # replaced by an object without it, or closed
        return False


def _say(message: str) -> None:
    print(f"robomodel: {message}", file=sys.stderr, flush=True)
