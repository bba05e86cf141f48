"""The Zenoh bus: the shared belief, advisories and aircraft for the crew's tablet.

- ``schemas``: key expressions (:class:`Keys`), payload builders and the strict
  :func:`decode` that publisher, advisory endpoint and tests share (the wire format,
  once); JSON Schema twins in ``docs/schemas/``.

Zenoh sessions are injected (as the MAVLink link is), so the publisher and the endpoint
can be tested with real sessions on loopback or with a fake.
"""

from gcs_bridge.bus.schemas import Keys, PayloadError, decode, encode

__all__ = ["Keys", "PayloadError", "decode", "encode"]
