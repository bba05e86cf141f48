"""A lossy radio between a ground station and a vehicle: a UDP relay in its own process.

``python -m sim.vehicle.radio --to 127.0.0.1:14560 --loss 0.3 --latency-ms 300 --seed 1``
listens on ``--listen`` (default an ephemeral port on 127.0.0.1, printed on the first line of
stdout as ``listening on HOST:PORT``) for the ground station, forwards every datagram to the
vehicle at ``--to`` and the vehicle's answers back to the last ground-station address heard.
Each datagram (one MAVLink frame, as pymavlink's UDP links send them) is dropped with
probability ``--loss`` in each direction, independently (two seeded generators), and the
others are delayed by ``--latency-ms``. It knows nothing of MAVLink: it stands for the radio
and the network, not for either end, so neither end's own loss model is involved.
Runs until SIGTERM or SIGINT, then prints ``forwarded UP DOWN dropped UP DOWN`` on stderr.
"""

from __future__ import annotations

import argparse
import heapq
import itertools
import random
import select
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType

__all__ = ["Radio", "main", "radio_process"]

_MAX_DATAGRAM = 65535


def _address(text: str) -> tuple[str, int]:
    host, _, port = text.rpartition(":")
    if not port.isdigit() or not 0 <= int(port) < 65536:
        raise argparse.ArgumentTypeError(f"expected HOST:PORT, got {text!r}")
    return host or "127.0.0.1", int(port)


class Radio:
    """Two sockets and two delay queues; :meth:`serve` forwards until ``stop()``."""

    def __init__(
        self,
        listen: tuple[str, int],
        vehicle: tuple[str, int],
        loss: float,
        latency_s: float,
        seed: int,
    ) -> None:
        if not 0.0 <= loss < 1.0 or latency_s < 0.0:
            raise ValueError("loss must be in [0, 1) and latency not negative")
        self.gcs_side = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.gcs_side.bind(listen)
        self.vehicle_side = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.vehicle_side.bind((listen[0], 0))
        self.vehicle = vehicle
        self.loss, self.latency_s = loss, latency_s
        self.rng = {"up": random.Random(f"{seed}:up"), "down": random.Random(f"{seed}:down")}
        self.forwarded = {"up": 0, "down": 0}
        self.dropped = {"up": 0, "down": 0}
        self._gcs: tuple[str, int] | None = None
        self._queue: list[tuple[float, int, str, bytes]] = []
        self._tie = itertools.count()
        self._running = True

    @property
    def address(self) -> tuple[str, int]:
        return self.gcs_side.getsockname()

    def stop(self) -> None:
        self._running = False

    def serve(self) -> None:
        while self._running:
            due = self._queue[0][0] - time.monotonic() if self._queue else 0.2
            ready, _, _ = select.select(
                [self.gcs_side, self.vehicle_side], [], [], max(0.0, min(due, 0.2))
            )
            for sock in ready:
                data, sender = sock.recvfrom(_MAX_DATAGRAM)
                if sock is self.gcs_side:
                    self._gcs = sender
                self._take("up" if sock is self.gcs_side else "down", data)
            self._release()

    def _take(self, direction: str, data: bytes) -> None:
        if self.rng[direction].random() < self.loss:
            self.dropped[direction] += 1
            return
        heapq.heappush(
            self._queue, (time.monotonic() + self.latency_s, next(self._tie), direction, data)
        )

    def _release(self) -> None:
        now = time.monotonic()
        while self._queue and self._queue[0][0] <= now:
            _, _, direction, data = heapq.heappop(self._queue)
            try:
                if direction == "up":
                    self.vehicle_side.sendto(data, self.vehicle)
                elif self._gcs is not None:
                    self.gcs_side.sendto(data, self._gcs)
                else:
                    continue
            except OSError:  # the other end is not there (yet): the radio loses it
                continue
            self.forwarded[direction] += 1

    def close(self) -> None:
        self.gcs_side.close()
        self.vehicle_side.close()


@contextmanager
def radio_process(
    vehicle_port: int, loss: float = 0.0, latency_s: float = 0.0, seed: int = 0
) -> Iterator[int]:
    """Run a radio to ``127.0.0.1:vehicle_port`` in a child process; yields its listening port."""
    proc = subprocess.Popen(
        [
            sys.executable, "-m", "sim.vehicle.radio", "--to", f"127.0.0.1:{vehicle_port}",
            "--loss", repr(loss), "--latency-ms", repr(latency_s * 1000), "--seed", str(seed),
        ],
        stdout=subprocess.PIPE,
        text=True,
    )  # fmt: skip
    try:
        assert proc.stdout is not None
        line = proc.stdout.readline()
        if not line.startswith("listening on "):
            raise OSError(f"the radio did not start: {line!r}")
        yield int(line.rsplit(":", 1)[1])
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        if proc.stdout is not None:
            proc.stdout.close()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m sim.vehicle.radio", description=__doc__)
    parser.add_argument("--listen", type=_address, default=("127.0.0.1", 0), metavar="HOST:PORT")
    parser.add_argument("--to", type=_address, required=True, metavar="HOST:PORT")
    parser.add_argument("--loss", type=float, default=0.0, metavar="P")
    parser.add_argument("--latency-ms", type=float, default=0.0, metavar="MS")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    try:
        radio = Radio(args.listen, args.to, args.loss, args.latency_ms / 1000, args.seed)
    except (ValueError, OSError) as exc:
        print(f"radio: {exc}", file=sys.stderr)
        return 2

    def on_signal(_signum: int, _frame: FrameType | None) -> None:
        radio.stop()

    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, on_signal)
    host, port = radio.address
    print(f"listening on {host}:{port}", flush=True)
    try:
        radio.serve()
    finally:
        radio.close()
    up, down = radio.forwarded["up"], radio.forwarded["down"]
    print(
        f"forwarded {up} {down} dropped {radio.dropped['up']} {radio.dropped['down']}", flush=True
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
