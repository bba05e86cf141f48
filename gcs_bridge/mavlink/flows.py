"""Several exchanges, one after the other per vehicle, on several vehicles at once.

A *flow* is a generator that yields the :class:`~gcs_bridge.mavlink.operation.Operation` it
needs next, is sent that operation's outcome when it finishes, and returns its own result
(e.g. a verified upload: the upload, then the download back, then the comparison). One
flow is one vehicle's sequence; :func:`run_flows` runs many on one ground station at once,
so uploads to two vehicles take as long as the slower, not the sum; :class:`FlowSet` runs
them as a caller that pumps for its own reasons goes.
"""

from __future__ import annotations

from collections.abc import Generator, Sequence
from typing import TYPE_CHECKING, Any, TypeVar

from gcs_bridge.mavlink.operation import Operation

if TYPE_CHECKING:
    from gcs_bridge.mavlink.station import GroundStation

__all__ = ["Flow", "FlowSet", "run_flows"]

T = TypeVar("T")

#: yields operations, is sent their outcomes, returns a result
Flow = Generator[Operation[Any], Any, T]


class FlowSet:
    """``flows`` started side by side on ``station``; :meth:`poll` after each pump moves on
    every flow whose operation has finished, so a caller that pumps for its own reasons
    (waiting for something else too) runs them as it goes."""

    def __init__(self, station: GroundStation, flows: Sequence[Flow[T]]) -> None:
        self.station = station
        self.flows = list(flows)
        self.results: list[Any] = [None] * len(self.flows)
        self.running: dict[int, Operation[Any]] = {}
        for i in range(len(self.flows)):
            self._advance(i, None)

    @property
    def done(self) -> bool:
        return not self.running

    def _advance(self, i: int, outcome: Any) -> None:
        while True:
            try:
                op = self.flows[i].send(outcome)
            except StopIteration as stop:
                self.results[i] = stop.value
                return
            self.station.start(op)
            if not op.done:
                self.running[i] = op
                return
            outcome = op.outcome  # finished at once (e.g. a send error): go on

    def poll(self) -> bool:
        """Move on the flows whose operations finished; whether all have returned."""
        for i, op in list(self.running.items()):
            if op.done:
                del self.running[i]
                self._advance(i, op.outcome)
        return self.done


def run_flows(station: GroundStation, flows: Sequence[Flow[T]]) -> list[T]:
    """Run ``flows`` side by side on ``station`` (each operation as soon as its flow asks for
    it) and pump until all have returned; their results, in order."""
    flowset = FlowSet(station, flows)
    while not flowset.poll():
        station.pump(max_wait=1.0)
    return flowset.results
