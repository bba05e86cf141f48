"""The Zenoh bus: the shared belief, advisories and aircraft for the crew's tablet.

- ``schemas``: key expressions (:class:`Keys`), payload builders and the strict
  :func:`decode` that publisher, advisory endpoint and tests share (the wire format,
  once); JSON Schema twins in ``docs/schemas/``.
- ``session``: :func:`open_session`, embedded peer mode on loopback (the ground station
  listens on ``DEFAULT_ENDPOINT``, the endpoint connects to it), ``--zenoh-config`` files.

Late joiners: the ground station keeps the latest payload of every key it published and
answers queries on ``wildfire/<incident>/**`` with them (a queryable); a subscriber asks
with ``session.get`` when it starts and again whenever the liveliness token
``wildfire/<incident>/alive/gcs`` appears, then follows the live puts.

Zenoh sessions are injected (as the MAVLink link is), so the publisher and the endpoint
can be tested with real sessions on loopback or with a fake.
"""

from gcs_bridge.bus.schemas import Keys, PayloadError, decode, encode

__all__ = ["Keys", "PayloadError", "decode", "encode"]
