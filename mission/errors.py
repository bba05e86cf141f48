"""The one error type of :mod:`mission`.

Every problem with a plan (a file that is not JSON, a NaN coordinate, a polygon with two
vertices, an unsupported command) is a :class:`PlanError`, a ``ValueError`` whose message
names the source (a file name or ``"<items>"``), the item index when there is one, and
what is wrong. ``result`` is the ``MAV_MISSION_RESULT`` a vehicle answers such an item with.
"""

from __future__ import annotations

from mission.items import MissionResult

__all__ = ["PlanError"]


class PlanError(ValueError):
    """An invalid plan: ``source``, optional item ``index``, ``reason`` and a ``result`` code."""

    def __init__(
        self,
        reason: str,
        *,
        source: str = "<items>",
        index: int | None = None,
        result: MissionResult = MissionResult.INVALID,
    ) -> None:
        where = source if index is None else f"{source}: item {index}"
        super().__init__(f"{where}: {reason}")
        self.source = source
        self.index = index
        self.reason = reason
        self.result = result
