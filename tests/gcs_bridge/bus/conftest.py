"""Real Zenoh sessions on free loopback ports (never 7447) and a subscriber that records."""

from __future__ import annotations

import socket
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import pytest
import zenoh

from gcs_bridge.bus.schemas import Keys
from gcs_bridge.bus.session import open_session

KEYS = Keys("test-incident")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def accepting(port: int) -> bool:
    """Whether something accepts TCP connections on ``127.0.0.1:port`` (a session listening)."""
    try:
        with socket.create_connection(("127.0.0.1", port), timeout=0.2):
            return True
    except OSError:
        return False


def wait_until(condition: Callable[[], object], timeout: float = 10.0) -> bool:
    """Poll ``condition`` until it holds; False after ``timeout`` (a network bound, not a
    speed claim)."""
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.01)
    return True


@dataclass(frozen=True)
class Message:
    key: str
    data: bytes
    encoding: str
    kind: zenoh.SampleKind


class Inbox:
    """Everything a subscriber received, in order; ``wait`` blocks on a condition."""

    def __init__(self) -> None:
        self.subscriber: zenoh.Subscriber | None = None
        self.messages: list[Message] = []
        self._cond = threading.Condition()

    def __call__(self, sample: zenoh.Sample) -> None:
        msg = Message(
            str(sample.key_expr), sample.payload.to_bytes(), str(sample.encoding), sample.kind
        )
        with self._cond:
            self.messages.append(msg)
            self._cond.notify_all()

    def wait(self, condition: Callable[[list[Message]], bool], timeout: float = 10.0) -> bool:
        with self._cond:
            return self._cond.wait_for(lambda: condition(self.messages), timeout)

    def on(self, key: str) -> list[Message]:
        with self._cond:
            return [m for m in self.messages if m.key == key]


@pytest.fixture
def endpoint() -> str:
    return f"tcp/127.0.0.1:{free_port()}"


@pytest.fixture
def gcs(endpoint) -> Iterator[zenoh.Session]:
    """The ground station's session, listening on ``endpoint``."""
    with open_session(listen=[endpoint]) as session:
        yield session


@pytest.fixture
def tablet(endpoint) -> Iterator[Callable[[], zenoh.Session]]:
    """Opens tablet sessions connected to ``endpoint`` (closed after the test)."""
    opened: list[zenoh.Session] = []

    def open_tablet() -> zenoh.Session:
        session = open_session(connect=[endpoint])
        opened.append(session)
        return session

    yield open_tablet
    for session in opened:
        session.close()


PROBE = f"{KEYS.root}/probe"


def subscribe(session: zenoh.Session, gcs: zenoh.Session) -> Inbox:
    """A recording subscriber on ``wildfire/<incident>/**``, returned once a put from ``gcs``
    reaches it (Zenoh's matching status turns true before puts are routed to a subscriber
    declared after the connection, so only a put that arrives proves the route)."""
    inbox = Inbox()
    inbox.subscriber = session.declare_subscriber(KEYS.all, inbox)
    deadline = time.monotonic() + 10.0
    while not inbox.wait(lambda m: any(x.key == PROBE for x in m), 0.05):
        assert time.monotonic() < deadline, "no route from the gcs to the subscriber"
        gcs.put(PROBE, b"probe")
    gcs.put(PROBE, b"last")  # in order after any probe in flight: drop them all
    assert inbox.wait(lambda m: any(x.data == b"last" for x in m), 10.0)
    with inbox._cond:
        inbox.messages[:] = [m for m in inbox.messages if m.key != PROBE]
    return inbox


class TokenWatch:
    """The PUT and DELETE samples of one liveliness token, seen from ``session``."""

    def __init__(self, session: zenoh.Session, key: str) -> None:
        self.key = key
        self.kinds: list[zenoh.SampleKind] = []
        self._cond = threading.Condition()
        self.subscriber = session.liveliness().declare_subscriber(key, self._on, history=True)

    def _on(self, sample: zenoh.Sample) -> None:
        if str(sample.key_expr) == self.key:
            with self._cond:
                self.kinds.append(sample.kind)
                self._cond.notify_all()

    def wait(self, *kinds: zenoh.SampleKind, timeout: float = 10.0) -> bool:
        """Until the samples seen are ``kinds``."""
        with self._cond:
            return self._cond.wait_for(lambda: self.kinds == list(kinds), timeout)
