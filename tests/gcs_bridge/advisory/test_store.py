"""The state store keeps only payloads the strict decoder accepts, on the keys that carry them."""

from __future__ import annotations

import json

from gcs_bridge.advisory.store import MAX_PER_KIND, StateStore
from gcs_bridge.bus import schemas
from gcs_bridge.bus.schemas import Keys, encode

KEYS = Keys("demo")


def _store() -> StateStore:
    t = iter(range(1000, 10_000))
    return StateStore(KEYS, clock=lambda: float(next(t)))


def _aircraft(i: str = "uas1") -> bytes:
    return encode(schemas.aircraft_payload(3, i, "uas", 37.4, -122.1, 60.0))


def test_a_valid_payload_is_kept_with_its_arrival_time_and_sequence():
    store = _store()
    e = store.ingest(KEYS.aircraft("uas1"), _aircraft())
    assert e is not None and e.schema == "aircraft" and e.seq == 1 and e.received == 1000.0
    assert store.get(KEYS.aircraft("uas1")).payload["lat"] == 37.4
    assert store.accepted == 1 and store.rejected == 0


def test_malformed_unexpected_and_mismatched_payloads_are_skipped_and_counted(caplog):
    store = _store()
    bad = [
        (KEYS.belief, b"\xff\xfe not json"),
        (KEYS.belief, b"[1, 2]"),
        (KEYS.belief, _aircraft()),  # the wrong schema for the key
        (KEYS.aircraft("uas2"), _aircraft("uas1")),  # id differs from the key's
        ("wildfire/demo/unknown", _aircraft()),
        ("wildfire/other/belief", _aircraft()),
        (KEYS.advisory, b"x" * (schemas.MAX_PAYLOAD_BYTES + 1)),
        (KEYS.status, json.dumps({"schema": "wildfire.status/9", "t_min": 1}).encode()),
    ]
    for key, data in bad:
        assert store.ingest(key, data) is None
    assert store.rejected == len(bad) and store.accepted == 0
    assert store.snapshot()["keys"] == {}
    assert "skipped a payload" in caplog.text


def test_a_flood_of_new_aircraft_ids_is_capped():
    store = _store()
    for i in range(MAX_PER_KIND + 10):
        store.ingest(KEYS.aircraft(f"a{i}"), _aircraft(f"a{i}"))
    assert len(store.latest("aircraft")) == MAX_PER_KIND
    assert store.ingest(KEYS.aircraft("a0"), _aircraft("a0")) is not None  # known ids update


def test_changes_return_only_what_is_newer_and_the_link_when_it_changed():
    store = _store()
    store.ingest(KEYS.aircraft("uas1"), _aircraft())
    seq, entries, link = store.changes(0)
    assert [e.key for e in entries] == [KEYS.aircraft("uas1")] and link is None
    store.set_alive(True)
    seq2, entries, link = store.changes(seq)
    assert entries == [] and link is not None and link.alive and link.seen
    store.set_alive(True)  # no change, no new sequence number
    assert store.seq == seq2
    store.set_alive(False)
    _, _, link = store.changes(seq2)
    assert link is not None and not link.alive and link.seen
    assert store.wait(store.seq, 0.0) is False
