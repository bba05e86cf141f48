"""The transfer state machines, message by message, with a fake clock and sender."""

from __future__ import annotations

import random

import pytest

from gcs_bridge.mavlink import (
    Address,
    Clear,
    Download,
    FakeClock,
    Result,
    Step,
    TransferConfig,
    Upload,
    decode_item,
)
from gcs_bridge.mavlink._wire import mavlink
from mission.items import MissionItem, MissionType
from tests.gcs_bridge.mavlink.helpers import (
    GCS,
    VEHICLE,
    Recorder,
    ack,
    count,
    from_vehicle,
    item_msg,
    request,
    waypoints,
)

CONFIG = TransferConfig()
#: a retry budget, as MAVSDK's and the MAVLink spec's (5 retries)
BUDGET = TransferConfig(max_retries=5)
ACCEPTED = mavlink.MAV_MISSION_ACCEPTED


def expire(op, clock):
    """Let the operation's timer run out once."""
    clock.advance(op.deadline - clock.now())
    op.poll()


def make_upload(items, mission_type=MissionType.MISSION, config=CONFIG):
    clock, sender = FakeClock(), Recorder()
    upload = Upload(items, mission_type, VEHICLE, GCS, sender, clock, config)
    return upload, sender, clock


def make_download(mission_type=MissionType.MISSION, config=CONFIG):
    clock, sender = FakeClock(), Recorder()
    return Download(mission_type, VEHICLE, GCS, sender, clock, config), sender, clock


def serve_upload(upload, n, mission_type=0):
    for seq in range(n):
        upload.handle(request(seq, mission_type))
    upload.handle(ack(ACCEPTED, mission_type))


# -- upload --------------------------------------------------------------------------
def test_upload_sends_count_then_each_requested_item_and_succeeds_on_ack():
    items = waypoints(5)
    upload, sender, _ = make_upload(items)
    upload.start()
    assert sender.types() == ["MISSION_COUNT"]
    assert sender.last().count == 5
    assert upload.step is Step.SEND_COUNT
    for seq in range(5):
        upload.handle(request(seq))
        assert sender.last().get_type() == "MISSION_ITEM_INT"
        assert decode_item(sender.last()) == items[seq]
    assert upload.step is Step.SEND_ITEMS
    upload.handle(ack(ACCEPTED))
    assert upload.done
    assert upload.outcome.result is Result.SUCCESS
    assert upload.step is Step.DONE


def test_upload_of_fence_uses_fence_mission_type_throughout():
    items = waypoints(4, MissionType.FENCE)
    upload, sender, _ = make_upload(items, MissionType.FENCE)
    upload.start()
    upload.handle(request(0, mission_type=0))  # a mission request is not ours
    assert sender.types() == ["MISSION_COUNT"]
    serve_upload(upload, 4, mission_type=1)
    assert upload.outcome.ok
    assert {m.mission_type for m in sender.sent} == {1}


def test_upload_rejects_two_current_items_before_sending():
    items = [MissionItem(seq=i, command=16, current=1) for i in range(2)]
    upload, sender, _ = make_upload(items)
    upload.start()
    assert upload.outcome.result is Result.INVALID_INPUT
    assert "exactly one current" in upload.outcome.detail
    assert sender.sent == []


@pytest.mark.parametrize(
    ("items", "why"),
    [
        ([], "nothing to upload"),
        ([MissionItem(seq=1, command=16, current=1)], "seq"),
        ([MissionItem(seq=0, command=16, current=1, mission_type=MissionType.FENCE)], "type"),
        ([MissionItem(seq=0, command=16, current=0)], "exactly one current"),
        ([MissionItem(seq=0, command=16, current=1, x=2**31)], "int32"),
        ([MissionItem(seq=0, command=70000, current=1)], "out of range"),
    ],
)
def test_upload_rejects_invalid_input_before_sending(items, why):
    upload, sender, _ = make_upload(items)
    upload.start()
    assert upload.outcome.result is Result.INVALID_INPUT
    assert why in upload.outcome.detail
    assert sender.sent == []


def test_upload_resends_count_while_vehicle_is_silent_then_gives_up_when_the_link_is_gone():
    upload, sender, clock = make_upload(waypoints(3))
    upload.start()
    while not upload.done:
        expire(upload, clock)
    assert set(sender.types()) == {"MISSION_COUNT"}
    assert len(sender.sent) > 5  # not a fixed count: as long as the link might be there
    assert clock.now() >= CONFIG.link_timeout_s
    assert upload.outcome.result is Result.TIMEOUT
    assert "never requested" in upload.outcome.detail
    assert "link lost" in upload.outcome.detail


def test_upload_keeps_retrying_while_the_vehicle_is_heard():
    upload, _, clock = make_upload(waypoints(3))
    upload.start()
    upload.handle(request(0))
    upload.handle(request(1))
    heartbeat = from_vehicle(mavlink.MAVLink_heartbeat_message(2, 3, 0, 0, 4, 3))
    for _ in range(100):
        expire(upload, clock)
        upload.handle(heartbeat)
    assert not upload.done
    assert upload.total_retries == 100


def test_upload_resends_items_but_gives_up_after_a_retry_budget():
    upload, sender, clock = make_upload(waypoints(3), config=BUDGET)
    upload.start()
    upload.handle(request(0))
    upload.handle(request(1))
    sent_before = len(sender.sent)
    for _ in range(BUDGET.max_retries + 1):
        expire(upload, clock)
    resent = sender.sent[sent_before:]  # a burst, then a quiet turn counts as a retry too
    assert [m.seq for m in resent] == [1] * min(BUDGET.max_retries, BUDGET.resend_burst)
    assert upload.outcome.result is Result.TIMEOUT
    assert "after item 1" in upload.outcome.detail
    assert upload.outcome.retries == BUDGET.max_retries


def test_upload_progress_resets_the_retry_count():
    upload, _, clock = make_upload(waypoints(3), config=BUDGET)
    heartbeat = from_vehicle(mavlink.MAVLink_heartbeat_message(2, 3, 0, 0, 4, 3))
    upload.start()
    for seq in range(3):
        for _ in range(BUDGET.max_retries):
            expire(upload, clock)
            upload.handle(heartbeat)  # answers come only after 5 resends: the timer backs off
        upload.handle(request(seq))
    upload.handle(ack(ACCEPTED))
    assert upload.outcome.ok
    assert upload.outcome.retries == 3 * BUDGET.max_retries


def test_upload_timers_follow_the_measured_round_trip():
    upload, _, clock = make_upload(waypoints(20))
    upload.start()
    assert upload.deadline - clock.now() == pytest.approx(CONFIG.timeout_s)
    for seq in range(10):
        clock.advance(0.3)  # a 300 ms round trip
        upload.handle(request(seq))
    assert upload.rtt.srtt == pytest.approx(0.3)
    timeout = upload.deadline - clock.now()
    assert 0.3 < timeout < 0.5
    fast, _, fast_clock = make_upload(waypoints(20))
    fast.start()
    for seq in range(10):
        fast_clock.advance(0.001)
        fast.handle(request(seq))
    assert fast.deadline - fast_clock.now() == pytest.approx(CONFIG.min_timeout_s)


def test_upload_restarts_when_the_vehicle_cancels_it():
    upload, sender, _ = make_upload(waypoints(4))
    upload.start()
    upload.handle(request(0))
    upload.handle(request(1))
    upload.handle(ack(mavlink.MAV_MISSION_OPERATION_CANCELLED))
    assert not upload.done
    assert sender.types()[-1] == "MISSION_COUNT"
    serve_upload(upload, 4)
    assert upload.outcome.ok
    assert upload.outcome.restarts == 1


def test_upload_restarts_when_a_live_vehicle_stops_requesting():
    upload, sender, clock = make_upload(waypoints(4))
    upload.start()
    upload.handle(request(0))
    heartbeat = from_vehicle(mavlink.MAVLink_heartbeat_message(2, 3, 0, 0, 4, 3))
    while clock.now() < CONFIG.restart_after_s + 0.5:
        expire(upload, clock)
        upload.handle(heartbeat)
    assert "MISSION_COUNT" in sender.types()[2:]
    assert upload.restarts == 1
    serve_upload(upload, 4)
    assert upload.outcome.ok


def test_upload_resends_in_a_burst_then_leaves_the_vehicle_its_turn():
    upload, sender, clock = make_upload(waypoints(4))
    upload.start()
    upload.handle(request(0))
    clock.advance(0.002)
    upload.handle(request(1))  # a round trip of 2 ms: the burst runs at the 10 ms floor
    sent = len(sender.sent)
    for _ in range(CONFIG.resend_burst):
        expire(upload, clock)
    assert [m.seq for m in sender.sent[sent:]] == [1] * CONFIG.resend_burst
    expire(upload, clock)  # the vehicle's turn: nothing is sent for vehicle_turn_s
    assert len(sender.sent) == sent + CONFIG.resend_burst
    assert upload.deadline - clock.now() == pytest.approx(CONFIG.vehicle_turn_s)
    assert upload.quiet_turns == 1
    expire(upload, clock)  # no re-request came: the next burst
    assert sender.last().seq == 1


def test_upload_goes_on_when_a_vehicle_that_ignores_duplicates_re_requests():
    """MAVSDK's server: a lost request is re-sent 0.5 s after the last item it heard."""
    upload, sender, clock = make_upload(waypoints(3))
    upload.start()
    upload.handle(request(0))
    upload.handle(request(1))  # item 1 arrives; the request for 2 is lost
    last_item_at, sent = clock.now(), len(sender.sent)
    while clock.now() - last_item_at < 0.5:
        clock.advance(0.001)
        upload.poll()
        if len(sender.sent) > sent:
            last_item_at, sent = clock.now(), len(sender.sent)  # a duplicate restarts its timer
        assert clock.now() < 1.0, "the resends keep the vehicle from asking again"
    upload.handle(request(2))
    upload.handle(ack(ACCEPTED))
    assert upload.outcome.ok
    assert upload.outcome.restarts == 0


def test_download_starts_again_when_the_vehicle_stops_serving_it():
    download, sender, clock = make_download()
    items = waypoints(3)
    download.start()
    download.handle(count(3))
    download.handle(item_msg(items[0]))
    while clock.now() < CONFIG.restart_after_s + 0.5 and download.restarts == 0:
        expire(download, clock)
        download.handle(from_vehicle(mavlink.MAVLink_heartbeat_message(2, 3, 0, 0, 4, 3)))
    assert download.restarts == 1
    assert sender.last().get_type() == "MISSION_REQUEST_LIST"
    download.handle(count(3))
    for item in items:
        download.handle(item_msg(item))
    assert download.outcome.ok
    assert list(download.outcome.items) == items


HEARTBEAT = from_vehicle(mavlink.MAVLink_heartbeat_message(2, 3, 0, 0, 4, 3))


def drive(op, sender, clock, answer, until_s=600.0):
    """Run ``op`` against a vehicle that heartbeats at every timeout and answers each message
    ``sender`` got with ``answer(msg)`` (a list of messages), until it finishes or ``until_s``."""
    seen = 0
    while not op.done and clock.now() < until_s:
        while seen < len(sender.sent) and not op.done:
            seen += 1
            for reply in answer(sender.sent[seen - 1]):
                op.handle(reply)
        if not op.done:
            expire(op, clock)
            op.handle(HEARTBEAT)


class DroppingUploadServer:
    """MAVSDK's server over a bad link: each attempt is abandoned silently (heartbeats go on)
    once it holds item ``drops[k]``, while it is busy ``MISSION_COUNT`` is ignored, and a
    new attempt starts from item 0."""

    def __init__(self, n, drops):
        self.n, self.drops, self.attempts, self.next = n, list(drops), 0, None

    def __call__(self, msg):
        kind = msg.get_type()
        if kind == "MISSION_COUNT" and self.next is None:
            self.attempts += 1
            self.next = 0
            return [request(0)]
        if kind != "MISSION_ITEM_INT" or msg.seq != self.next:
            return []  # busy, or a duplicate: ignored
        if self.drops and msg.seq == self.drops[0]:
            self.drops.pop(0)
            self.next = None  # its requests for the next item were all lost: it abandons
            return []
        if msg.seq == self.n - 1:
            self.next = None
            return [ack(ACCEPTED)]
        self.next += 1
        return [request(self.next)]


def test_upload_follows_a_vehicle_that_keeps_dropping_it_and_starting_again_from_item_0():
    """The attempts after the first get no further than it for longer than stall_timeout_s:
    each restarted attempt moves items again, so the vehicle is still taking part."""
    drops = [15] + [12] * 29
    upload, sender, clock = make_upload(waypoints(20))
    vehicle = DroppingUploadServer(20, drops)
    upload.start()
    drive(upload, sender, clock, vehicle)
    assert upload.outcome.ok, upload.outcome.describe()
    assert upload.outcome.restarts == len(drops) == vehicle.attempts - 1
    assert clock.now() > 1.2 * CONFIG.stall_timeout_s


def test_upload_gives_up_on_a_heard_vehicle_that_takes_no_item_in_any_attempt():
    """It heartbeats and asks for item 0 after every MISSION_COUNT but never for item 1."""
    upload, sender, clock = make_upload(waypoints(5))
    vehicle = DroppingUploadServer(5, [0] * 1000)
    upload.start()
    drive(upload, sender, clock, vehicle)
    assert upload.outcome.result is Result.TIMEOUT
    assert "heard but no item crossed the link" in upload.outcome.detail
    assert CONFIG.stall_timeout_s <= clock.now() < CONFIG.stall_timeout_s + 5
    assert upload.outcome.restarts >= 5


def test_upload_gives_up_on_a_heard_vehicle_that_ignores_the_protocol():
    upload, sender, clock = make_upload(waypoints(5))
    upload.start()
    drive(upload, sender, clock, lambda _msg: [])
    assert set(sender.types()) == {"MISSION_COUNT"}
    assert upload.outcome.result is Result.TIMEOUT
    assert "never requested" in upload.outcome.detail
    assert "heard but no item crossed the link" in upload.outcome.detail
    assert CONFIG.stall_timeout_s <= clock.now() < CONFIG.stall_timeout_s + 5


class DroppingDownloadServer:
    """A vehicle that answers every ``MISSION_REQUEST_LIST`` and serves the attempt's items
    in order up to ``serves[k]`` (all of them when the list runs out), then no more."""

    def __init__(self, items, serves):
        self.items, self.serves, self.limit = items, list(serves), 0

    def __call__(self, msg):
        kind = msg.get_type()
        if kind == "MISSION_REQUEST_LIST":
            self.limit = self.serves.pop(0) if self.serves else len(self.items)
            return [count(len(self.items))]
        if kind == "MISSION_REQUEST_INT" and msg.seq < self.limit:
            return [item_msg(self.items[msg.seq])]
        return []


def test_download_follows_a_vehicle_that_keeps_dropping_it():
    items = waypoints(10)
    download, sender, clock = make_download()
    download.start()
    drive(download, sender, clock, DroppingDownloadServer(items, [6] + [4] * 29))
    assert download.outcome.ok, download.outcome.describe()
    assert list(download.outcome.items) == items
    assert download.outcome.restarts == 30
    assert clock.now() > 1.2 * CONFIG.stall_timeout_s


def test_download_gives_up_on_a_heard_vehicle_that_answers_the_list_but_serves_nothing():
    download, sender, clock = make_download()
    download.start()
    drive(download, sender, clock, DroppingDownloadServer(waypoints(3), [0] * 1000))
    assert download.outcome.result is Result.TIMEOUT
    assert "item 0 of 3 never arrived" in download.outcome.detail
    assert "heard but no item crossed the link" in download.outcome.detail
    assert CONFIG.stall_timeout_s <= clock.now() < CONFIG.stall_timeout_s + 5
    assert download.outcome.restarts >= 5


def test_clear_gives_up_on_a_heard_vehicle_that_never_acknowledges():
    clock, sender = FakeClock(), Recorder()
    clear = Clear(MissionType.MISSION, VEHICLE, GCS, sender, clock, CONFIG)
    clear.start()
    drive(clear, sender, clock, lambda _msg: [])
    assert clear.outcome.result is Result.TIMEOUT
    assert "heard but never answered" in clear.outcome.detail


def test_upload_tolerates_ardupilot_invalid_sequence_nack():
    upload, sender, clock = make_upload(waypoints(4))
    upload.start()
    upload.handle(request(0))
    upload.handle(request(1))
    upload.handle(ack(mavlink.MAV_MISSION_INVALID_SEQUENCE))
    assert not upload.done
    clock.advance(1.0)  # ArduPilot re-requests after about a second
    upload.handle(request(1))
    upload.handle(request(2))
    upload.handle(ack(mavlink.MAV_MISSION_INVALID_SEQUENCE))
    upload.handle(request(3))
    upload.handle(ack(ACCEPTED))
    assert upload.outcome.ok
    assert upload.outcome.nacks_tolerated == 2
    assert [m.seq for m in sender.sent[1:]] == [0, 1, 1, 2, 3]


def test_upload_times_out_reporting_nacks_when_vehicle_stops_after_one():
    upload, _, clock = make_upload(waypoints(4))
    upload.start()
    upload.handle(request(0))
    upload.handle(ack(mavlink.MAV_MISSION_INVALID_SEQUENCE))
    while not upload.done:
        expire(upload, clock)
    assert upload.outcome.result is Result.TIMEOUT
    assert "INVALID_SEQUENCE" in upload.outcome.detail


@pytest.mark.parametrize(
    ("code", "result"),
    [
        (mavlink.MAV_MISSION_NO_SPACE, Result.NO_SPACE),
        (mavlink.MAV_MISSION_DENIED, Result.DENIED),
        (mavlink.MAV_MISSION_UNSUPPORTED, Result.UNSUPPORTED),
        (mavlink.MAV_MISSION_UNSUPPORTED_FRAME, Result.UNSUPPORTED_FRAME),
        (mavlink.MAV_MISSION_INVALID_PARAM5_X, Result.INVALID_PARAM),
        (mavlink.MAV_MISSION_ERROR, Result.VEHICLE_ERROR),
        (99, Result.VEHICLE_ERROR),
    ],
)
def test_upload_fails_on_error_ack_and_reports_it(code, result):
    upload, _, _ = make_upload(waypoints(3))
    upload.start()
    upload.handle(request(0))
    upload.handle(ack(code))
    assert upload.outcome.result is result
    assert upload.outcome.ack_code == code
    assert "vehicle answered" in upload.outcome.detail


def test_upload_ignores_stale_accepted_ack_before_last_item():
    upload, _, _ = make_upload(waypoints(3))
    upload.start()
    upload.handle(ack(ACCEPTED))
    upload.handle(request(0))
    upload.handle(ack(ACCEPTED))
    assert not upload.done
    upload.handle(request(1))
    upload.handle(request(2))
    upload.handle(ack(ACCEPTED))
    assert upload.outcome.ok


def test_upload_answers_repeated_and_earlier_requests_and_ignores_out_of_range():
    items = waypoints(3)
    upload, sender, clock = make_upload(items)
    upload.start()
    for seq in (0, 0, 1, 0, 7, 1, 2):
        clock.advance(0.1)
        upload.handle(request(seq))
    assert [m.seq for m in sender.sent[1:]] == [0, 0, 1, 0, 1, 2]
    assert upload.ignored == 1


def test_upload_answers_a_duplicated_request_once():
    upload, sender, clock = make_upload(waypoints(3))
    upload.start()
    clock.advance(0.2)  # a 200 ms round trip
    upload.handle(request(0))
    clock.advance(0.01)
    upload.handle(request(0))  # asked before our item could have arrived
    assert [m.seq for m in sender.sent[1:]] == [0]
    clock.advance(0.2)
    upload.handle(request(0))
    assert [m.seq for m in sender.sent[1:]] == [0, 0]


def test_upload_answers_deprecated_mission_request_with_item_int():
    upload, sender, _ = make_upload(waypoints(1))
    upload.start()
    upload.handle(
        from_vehicle(mavlink.MAVLink_mission_request_message(GCS.system, GCS.component, 0, 0))
    )
    assert sender.last().get_type() == "MISSION_ITEM_INT"


def test_upload_ignores_other_systems_and_messages_for_other_gcs():
    upload, sender, _ = make_upload(waypoints(2))
    upload.start()
    upload.handle(request(0, src=Address(2, 1)))
    upload.handle(from_vehicle(mavlink.MAVLink_mission_request_int_message(254, 190, 0, 0)))
    assert sender.types() == ["MISSION_COUNT"]


def test_upload_waits_for_ack_after_last_item_and_reports_it_lost():
    upload, sender, clock = make_upload(waypoints(2))
    upload.start()
    upload.handle(request(0))
    upload.handle(request(1))
    while not upload.done:
        expire(upload, clock)
    assert [m.seq for m in sender.sent[3:]] == [1] * CONFIG.resend_burst
    assert clock.now() >= CONFIG.vehicle_turn_s  # a burst, then the vehicle's turn
    assert upload.outcome.result is Result.TIMEOUT
    assert upload.outcome.all_items_sent
    assert "no MISSION_ACK" in upload.outcome.detail


def test_upload_reports_connection_error_when_link_fails():
    upload, sender, _ = make_upload(waypoints(2))
    sender.fail = True
    upload.start()
    assert upload.outcome.result is Result.CONNECTION_ERROR


def test_upload_cancel_tells_vehicle_and_finishes_cancelled():
    upload, sender, _ = make_upload(waypoints(2))
    upload.start()
    upload.handle(request(0))
    upload.cancel()
    assert upload.outcome.result is Result.CANCELLED
    assert sender.last().get_type() == "MISSION_ACK"
    assert sender.last().type == mavlink.MAV_MISSION_OPERATION_CANCELLED
    upload.handle(request(1))
    assert sender.last().get_type() == "MISSION_ACK"


def test_operation_starts_only_once():
    upload, _, _ = make_upload(waypoints(1))
    upload.start()
    with pytest.raises(RuntimeError):
        upload.start()


def test_upload_does_not_crash_on_random_messages():
    rng = random.Random(5)
    upload, _, _ = make_upload(waypoints(5))
    upload.start()
    classes = [
        mavlink.MAVLink_mission_request_int_message,
        mavlink.MAVLink_mission_ack_message,
        mavlink.MAVLink_mission_count_message,
    ]
    for _ in range(500):
        cls = rng.choice(classes)
        fields = [255, 190] + [rng.randrange(0, 70) for _ in range(len(cls.fieldnames) - 2)]
        upload.handle(from_vehicle(cls(*fields)))
    assert upload.outcome is None or isinstance(upload.outcome.result, Result)


# -- download ------------------------------------------------------------------------
def test_download_requests_list_then_each_item_and_acks():
    items = waypoints(4)
    download, sender, _ = make_download()
    download.start()
    assert sender.types() == ["MISSION_REQUEST_LIST"]
    download.handle(count(4))
    for item in items:
        assert sender.last().get_type() == "MISSION_REQUEST_INT"
        assert sender.last().seq == item.seq
        download.handle(item_msg(item))
    assert sender.last().get_type() == "MISSION_ACK"
    assert sender.last().type == ACCEPTED
    assert download.outcome.ok
    assert list(download.outcome.items) == items


def test_download_of_empty_plan_acks_and_returns_nothing():
    download, sender, _ = make_download(MissionType.RALLY)
    download.start()
    download.handle(count(0, mission_type=2))
    assert download.outcome.ok
    assert download.outcome.items == ()
    assert sender.types() == ["MISSION_REQUEST_LIST", "MISSION_ACK"]


def test_download_times_out_when_vehicle_silent():
    download, sender, clock = make_download()
    download.start()
    while not download.done:
        expire(download, clock)
    assert set(sender.types()) == {"MISSION_REQUEST_LIST"}
    assert download.outcome.result is Result.TIMEOUT
    assert "link lost" in download.outcome.detail
    assert "never answered" in download.outcome.detail


def test_download_re_requests_lost_item_and_ignores_duplicates():
    items = waypoints(3)
    download, sender, clock = make_download()
    download.start()
    download.handle(count(3))
    download.handle(item_msg(items[0]))
    expire(download, clock)
    assert [m.seq for m in sender.sent if m.get_type() == "MISSION_REQUEST_INT"] == [0, 1, 1]
    download.handle(item_msg(items[0]))  # a late duplicate
    download.handle(count(3))  # a duplicate count
    download.handle(item_msg(items[1]))
    download.handle(item_msg(items[2]))
    assert download.outcome.ok
    assert list(download.outcome.items) == items


def test_download_re_requests_at_once_when_vehicle_skips_ahead():
    items = waypoints(3)
    download, sender, _ = make_download()
    download.start()
    download.handle(count(3))
    download.handle(item_msg(items[2]))
    assert [m.seq for m in sender.sent if m.get_type() == "MISSION_REQUEST_INT"] == [0, 0]


def test_download_gives_up_after_a_retry_budget_on_a_missing_item():
    download, _, clock = make_download(config=BUDGET)
    download.start()
    download.handle(count(3))
    for _ in range(BUDGET.max_retries + 1):
        expire(download, clock)
    assert download.outcome.result is Result.TIMEOUT
    assert "item 0 of 3" in download.outcome.detail


def test_download_fails_when_the_count_changes_midway():
    download, _, _ = make_download()
    download.start()
    download.handle(count(3))
    download.handle(count(3))
    assert not download.done
    download.handle(count(4))
    assert download.outcome.result is Result.PROTOCOL_ERROR
    assert "3 -> 4" in download.outcome.detail


def test_download_fails_on_error_ack():
    download, _, _ = make_download()
    download.start()
    download.handle(ack(mavlink.MAV_MISSION_DENIED))
    assert download.outcome.result is Result.DENIED


def test_download_ignores_items_of_other_store():
    download, _, _ = make_download(MissionType.FENCE)
    download.start()
    download.handle(count(1, mission_type=0))
    assert download.step is Step.REQUEST_LIST


# -- clear ---------------------------------------------------------------------------
def test_clear_sends_clear_all_and_succeeds_on_ack():
    clock, sender = FakeClock(), Recorder()
    clear = Clear(MissionType.FENCE, VEHICLE, GCS, sender, clock)
    clear.start()
    assert sender.types() == ["MISSION_CLEAR_ALL"]
    assert sender.last().mission_type == 1
    clear.handle(ack(ACCEPTED, mission_type=1))
    assert clear.outcome.ok


def test_clear_resends_then_times_out():
    clock, sender = FakeClock(), Recorder()
    clear = Clear(MissionType.MISSION, VEHICLE, GCS, sender, clock, TransferConfig(max_retries=2))
    clear.start()
    for _ in range(3):
        expire(clear, clock)
    assert sender.types() == ["MISSION_CLEAR_ALL"] * 3
    assert clear.outcome.result is Result.TIMEOUT


def test_transfer_config_rejects_impossible_values():
    with pytest.raises(ValueError, match="positive"):
        TransferConfig(timeout_s=0)
