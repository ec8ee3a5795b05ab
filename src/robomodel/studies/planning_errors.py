"""The mistakes of planning a motion: a joint motion (:mod:`robomodel.studies.planning`) or an
excitation for identification (:mod:`robomodel.studies.identification.excitation`)."""

from __future__ import annotations

from robomodel.core.errors import Error

__all__ = ["ExcitationError", "PlanningError"]


class PlanningError(Error, ValueError):
    """A motion that cannot be planned as asked: too short, off the reachable workspace,
    through a singularity, beyond the drives' limits at any duration."""


class ExcitationError(Error, ValueError):
    """An excitation that cannot be planned as asked; the message names the argument."""
