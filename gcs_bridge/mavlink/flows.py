"""Several exchanges, one after the other per vehicle, on several vehicles at once.

A *flow* is a generator that yields the :class:`~gcs_bridge.mavlink.operation.Operation` it
needs next, is sent that operation's outcome when it finishes, and returns its own result
(e.g. a verified upload: the upload, then the download back, then the comparison). One
flow is one vehicle's sequence; :func:`run_flows` runs many on one ground station at once,
so uploads to two vehicles take as long as the slower, not the sum.
"""

from __future__ import annotations

from collections.abc import Generator, Sequence
from typing import TYPE_CHECKING, Any, TypeVar

from gcs_bridge.mavlink.operation import Operation

if TYPE_CHECKING:
    from gcs_bridge.mavlink.station import GroundStation

__all__ = ["Flow", "run_flows"]

T = TypeVar("T")

#: yields operations, is sent their outcomes, returns a result
Flow = Generator[Operation[Any], Any, T]


def run_flows(station: GroundStation, flows: Sequence[Flow[T]]) -> list[T]:
    """Run ``flows`` side by side on ``station`` (each operation as soon as its flow asks for
    it) and pump until all have returned; their results, in order."""
    results: list[Any] = [None] * len(flows)
    running: dict[int, Operation[Any]] = {}

    def advance(i: int, outcome: Any) -> None:
        while True:
            try:
                op = flows[i].send(outcome)
            except StopIteration as stop:
                results[i] = stop.value
                return
            station.start(op)
            if not op.done:
                running[i] = op
                return
            outcome = op.outcome  # finished at once (e.g. a send error): go on

    for i in range(len(flows)):
        advance(i, None)
    while running:
        station.pump(max_wait=1.0)
        for i, op in list(running.items()):
            if op.done:
                del running[i]
                advance(i, op.outcome)
    return results
