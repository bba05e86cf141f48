"""The mission transfer engine: upload, download and clear of mission, fence and rally plans.

One protocol serves the three stores (``mission_type`` 0, 1, 2), so one engine serves them:
each transfer is an :class:`~gcs_bridge.mavlink.operation.Operation` with an explicit
:class:`Step`, the retry and timeout logic of its base class, and one finishing point
that reports a :class:`TransferOutcome` with a closed :class:`Result`.

Tolerances, from what real autopilots do:
- ArduPilot answers an out-of-sequence item with ``MISSION_ACK(INVALID_SEQUENCE)`` and then
  carries on requesting: an upload counts that NACK and keeps going (the timer still runs).
- Requests may repeat, go back, or arrive out of range (a corrupted or stale frame): the
  upload answers any in-range request and ignores the others, and a request repeated
  within a quarter of ``item_timeout_s`` (a network duplicate) is answered once.
- An ``ACCEPTED`` ACK before the last item was requested is stale (a duplicate from an
  earlier transfer) and is ignored.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum

from gcs_bridge.mavlink._wire import Address, Message, decode_item, encode_item, mavlink
from gcs_bridge.mavlink.clock import Clock
from gcs_bridge.mavlink.operation import Operation, Sender
from gcs_bridge.mavlink.validate import validate_items
from mission.items import MissionItem, MissionType

__all__ = [
    "Clear",
    "Download",
    "Result",
    "Step",
    "TransferConfig",
    "TransferOutcome",
    "Upload",
]


class Result(Enum):
    """How a transfer ended. Closed: every outcome is one of these."""

    SUCCESS = "success"
    TIMEOUT = "timeout"
    DENIED = "denied"
    INVALID_PARAM = "invalid parameter"
    INVALID_SEQUENCE = "invalid sequence"
    UNSUPPORTED = "unsupported"
    UNSUPPORTED_FRAME = "unsupported frame"
    NO_SPACE = "no space"
    CANCELLED = "cancelled"
    VEHICLE_ERROR = "vehicle error"
    PROTOCOL_ERROR = "protocol error"
    INVALID_INPUT = "invalid input"
    CONNECTION_ERROR = "connection error"
    MISMATCH = "verification mismatch"


#: MAV_MISSION_RESULT of an ACK -> Result
_ACK_RESULTS: dict[int, Result] = {
    mavlink.MAV_MISSION_ACCEPTED: Result.SUCCESS,
    mavlink.MAV_MISSION_ERROR: Result.VEHICLE_ERROR,
    mavlink.MAV_MISSION_UNSUPPORTED_FRAME: Result.UNSUPPORTED_FRAME,
    mavlink.MAV_MISSION_UNSUPPORTED: Result.UNSUPPORTED,
    mavlink.MAV_MISSION_NO_SPACE: Result.NO_SPACE,
    mavlink.MAV_MISSION_INVALID: Result.INVALID_PARAM,
    **dict.fromkeys(range(6, 13), Result.INVALID_PARAM),  # INVALID_PARAM1..7
    mavlink.MAV_MISSION_INVALID_SEQUENCE: Result.INVALID_SEQUENCE,
    mavlink.MAV_MISSION_DENIED: Result.DENIED,
    mavlink.MAV_MISSION_OPERATION_CANCELLED: Result.CANCELLED,
}


class Step(Enum):
    """Where a transfer is."""

    SEND_COUNT = "sent MISSION_COUNT, waiting for the first request"
    SEND_ITEMS = "sending items as the vehicle requests them"
    REQUEST_LIST = "sent MISSION_REQUEST_LIST, waiting for MISSION_COUNT"
    REQUEST_ITEMS = "requesting items one by one"
    CLEAR_ALL = "sent MISSION_CLEAR_ALL, waiting for the ACK"
    DONE = "finished"


@dataclass(frozen=True)
class TransferConfig:
    """Timeouts and retries (the MAVLink mission protocol's defaults).

    ``timeout_s``: waiting for an answer to MISSION_COUNT, MISSION_REQUEST_LIST,
    MISSION_CLEAR_ALL or the final item (default 1.5 s). ``item_timeout_s``: waiting for
    the next request during an upload, or the next item during a download (default 0.25 s).
    ``max_retries``: consecutive timeouts without progress before giving up (default 5;
    raise it for lossy radios).
    """

    timeout_s: float = 1.5
    item_timeout_s: float = 0.25
    max_retries: int = 5

    def __post_init__(self) -> None:
        if self.timeout_s <= 0 or self.item_timeout_s <= 0 or self.max_retries < 0:
            raise ValueError("timeouts must be positive and max_retries not negative")


@dataclass(frozen=True)
class TransferOutcome:
    """The end of a transfer: ``result``, the items (downloads), and what happened."""

    result: Result
    mission_type: MissionType
    items: tuple[MissionItem, ...] = ()
    detail: str = ""
    ack_code: int | None = None
    retries: int = 0
    nacks_tolerated: int = 0
    all_items_sent: bool = False

    @property
    def ok(self) -> bool:
        return self.result is Result.SUCCESS

    def describe(self) -> str:
        text = self.result.value
        return f"{text}: {self.detail}" if self.detail else text


class _Transfer(Operation[TransferOutcome]):
    """What upload, download and clear share: the store, the step, the outcome."""

    def __init__(
        self,
        mission_type: MissionType,
        target: Address,
        own: Address,
        send: Sender,
        clock: Clock,
        config: TransferConfig = TransferConfig(),
    ) -> None:
        super().__init__(target, own, send, clock, config.max_retries)
        self.mission_type = MissionType(mission_type)
        self.config = config
        self._step = Step.DONE
        self.nacks_tolerated = 0
        self.ignored = 0

    def _concerns_us(self, msg: Message) -> bool:
        return (
            super()._concerns_us(msg)
            and getattr(msg, "mission_type", self.mission_type) == self.mission_type
        )

    @property
    def step(self) -> Step:
        return Step.DONE if self.done else self._step

    def _outcome(self, result: Result, detail: str = "", **fields: object) -> TransferOutcome:
        return TransferOutcome(
            result=result,
            mission_type=self.mission_type,
            detail=detail,
            retries=self.total_retries,
            nacks_tolerated=self.nacks_tolerated,
            **fields,  # type: ignore[arg-type]
        )

    def _end(self, result: Result, detail: str = "", **fields: object) -> None:
        self._finish(self._outcome(result, detail, **fields))

    def _end_on_ack(self, code: int) -> None:
        result = _ACK_RESULTS.get(code, Result.VEHICLE_ERROR)
        name = mavlink.enums["MAV_MISSION_RESULT"].get(code)
        label = name.name if name is not None else str(code)
        self._end(result, f"vehicle answered {label}", ack_code=code)

    def _connection_error(self, reason: str) -> TransferOutcome:
        return self._outcome(Result.CONNECTION_ERROR, reason)

    def _ack(self, code: int) -> Message:
        return mavlink.MAVLink_mission_ack_message(
            self.target.system, self.target.component, code, self.mission_type
        )

    def cancel(self) -> None:
        """Tell the vehicle and finish with ``CANCELLED`` (no effect once finished)."""
        if self.done:
            return
        if self._started and self._send(self._ack(mavlink.MAV_MISSION_OPERATION_CANCELLED)):
            self._end(Result.CANCELLED, "cancelled by the ground station")
        elif not self._started:
            self._end(Result.CANCELLED, "cancelled before it started")


class Upload(_Transfer):
    """Upload ``items`` (validated before anything is sent)."""

    def __init__(
        self,
        items: Sequence[MissionItem],
        mission_type: MissionType,
        target: Address,
        own: Address,
        send: Sender,
        clock: Clock,
        config: TransferConfig = TransferConfig(),
    ) -> None:
        super().__init__(mission_type, target, own, send, clock, config)
        self.items = tuple(items)
        self._highest = -1
        self._last = -1
        self._last_sent_at = -1.0

    def _begin(self) -> None:
        problem = validate_items(self.items, self.mission_type)
        if problem is not None:
            self._end(Result.INVALID_INPUT, problem)
            return
        self._step = Step.SEND_COUNT
        self._send_count()

    def _send_count(self) -> None:
        msg = mavlink.MAVLink_mission_count_message(
            self.target.system, self.target.component, len(self.items), self.mission_type
        )
        if self._send(msg):
            self._arm(self.config.timeout_s)

    def _send_item(self, seq: int) -> None:
        if self._send(encode_item(self.items[seq], self.target)):
            last = seq == len(self.items) - 1
            self._arm(self.config.timeout_s if last else self.config.item_timeout_s)

    def _on_message(self, msg: Message) -> None:
        kind = msg.get_type()
        if kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
            self._on_request(msg.seq)
        elif kind == "MISSION_ACK":
            self._on_ack(msg.type)

    def _on_request(self, seq: int) -> None:
        if self._step not in (Step.SEND_COUNT, Step.SEND_ITEMS) or not 0 <= seq < len(self.items):
            self.ignored += 1
            return
        now = self._clock.now()
        if seq == self._last and now - self._last_sent_at < self.config.item_timeout_s / 4:
            self.ignored += 1  # a duplicated request: answering it twice floods slow links
            return
        if seq > self._highest:
            self._highest = seq
            self._progress()
        self._step = Step.SEND_ITEMS
        self._last, self._last_sent_at = seq, now
        self._send_item(seq)

    def _on_ack(self, code: int) -> None:
        if code == mavlink.MAV_MISSION_INVALID_SEQUENCE:
            self.nacks_tolerated += 1
        elif code != mavlink.MAV_MISSION_ACCEPTED:
            self._end_on_ack(code)
        elif self._all_sent:
            self._end(Result.SUCCESS, all_items_sent=True, ack_code=code)
        else:
            self.ignored += 1

    @property
    def _all_sent(self) -> bool:
        return self._highest == len(self.items) - 1

    def _on_timeout(self) -> None:
        if self._step is Step.SEND_COUNT:
            self._send_count()
        else:
            self._send_item(self._last)

    def _timed_out(self) -> TransferOutcome:
        if self._step is Step.SEND_COUNT:
            detail = "the vehicle never requested an item"
        elif self._all_sent:
            detail = "no MISSION_ACK after the last item"
        else:
            detail = f"the vehicle stopped requesting after item {self._highest}"
        if self.nacks_tolerated:
            detail += f" ({self.nacks_tolerated} INVALID_SEQUENCE NACKs)"
        return self._outcome(Result.TIMEOUT, detail, all_items_sent=self._all_sent)


class Download(_Transfer):
    """Download the vehicle's ``mission_type`` plan."""

    def __init__(
        self,
        mission_type: MissionType,
        target: Address,
        own: Address,
        send: Sender,
        clock: Clock,
        config: TransferConfig = TransferConfig(),
    ) -> None:
        super().__init__(mission_type, target, own, send, clock, config)
        self.count = -1
        self._items: list[MissionItem] = []

    def _begin(self) -> None:
        self._step = Step.REQUEST_LIST
        self._request_list()

    def _request_list(self) -> None:
        msg = mavlink.MAVLink_mission_request_list_message(
            self.target.system, self.target.component, self.mission_type
        )
        if self._send(msg):
            self._arm(self.config.timeout_s)

    def _request_item(self) -> None:
        msg = mavlink.MAVLink_mission_request_int_message(
            self.target.system, self.target.component, len(self._items), self.mission_type
        )
        if self._send(msg):
            self._arm(self.config.item_timeout_s)

    def _on_message(self, msg: Message) -> None:
        kind = msg.get_type()
        if kind == "MISSION_COUNT" and self._step is Step.REQUEST_LIST:
            self._progress()
            self.count = msg.count
            self._step = Step.REQUEST_ITEMS
            self._next_or_finish()
        elif kind == "MISSION_COUNT" and msg.count != self.count:
            detail = f"the vehicle's plan changed during the download ({self.count} -> {msg.count})"
            self._end(Result.PROTOCOL_ERROR, detail)
        elif kind == "MISSION_ITEM_INT" and self._step is Step.REQUEST_ITEMS:
            self._on_item(msg)
        elif kind == "MISSION_ACK" and msg.type != mavlink.MAV_MISSION_ACCEPTED:
            if msg.type == mavlink.MAV_MISSION_INVALID_SEQUENCE:
                self.nacks_tolerated += 1
            else:
                self._end_on_ack(msg.type)
        else:
            self.ignored += 1

    def _on_item(self, msg: Message) -> None:
        expected = len(self._items)
        if msg.seq != expected:
            self.ignored += 1
            if msg.seq > expected:
                self._request_item()
            return
        self._progress()
        self._items.append(decode_item(msg))
        self._next_or_finish()

    def _next_or_finish(self) -> None:
        if len(self._items) < self.count:
            self._request_item()
        elif self._send(self._ack(mavlink.MAV_MISSION_ACCEPTED)):
            self._end(Result.SUCCESS, items=tuple(self._items))

    def _on_timeout(self) -> None:
        if self._step is Step.REQUEST_LIST:
            self._request_list()
        else:
            self._request_item()

    def _timed_out(self) -> TransferOutcome:
        if self._step is Step.REQUEST_LIST:
            detail = "the vehicle never answered MISSION_REQUEST_LIST"
        else:
            detail = f"item {len(self._items)} of {self.count} never arrived"
        return self._outcome(Result.TIMEOUT, detail)


class Clear(_Transfer):
    """Clear the vehicle's ``mission_type`` plan (``MISSION_CLEAR_ALL``)."""

    def _begin(self) -> None:
        self._step = Step.CLEAR_ALL
        self._on_timeout()

    def _on_message(self, msg: Message) -> None:
        if msg.get_type() == "MISSION_ACK":
            self._end_on_ack(msg.type)

    def _on_timeout(self) -> None:
        msg = mavlink.MAVLink_mission_clear_all_message(
            self.target.system, self.target.component, self.mission_type
        )
        if self._send(msg):
            self._arm(self.config.timeout_s)

    def _timed_out(self) -> TransferOutcome:
        return self._outcome(Result.TIMEOUT, "no MISSION_ACK to MISSION_CLEAR_ALL")
