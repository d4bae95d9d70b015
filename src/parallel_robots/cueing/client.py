"""A Python client of the set-point server and a simulated-hardware endpoint (issue 19).

* `CueClient` sends cue, pose or measured datagrams (binary or JSON, `cueing.server` formats) with an
  increasing sequence number and the wall-clock timestamp, receives set-points on its own socket, and
  queries the status endpoint;
* `SimulatedHardware` stands in for the motion platform's drives: it receives set-points, integrates them
  as a first-order actuator (q̇ = (q_set − q)/τ, exact for a set-point held between two datagrams), keeps
  every set-point it received, and can send its measured positions back to the server.

Both bind to 127.0.0.1 by default, so everything runs on one machine.
"""

from __future__ import annotations

import json
import math
import socket
import threading
import time

import numpy as np

from .server import DatagramError, Setpoint, decode_setpoint, encode_input, encode_input_json, parse_address

__all__ = ["CueClient", "SimulatedHardware", "query_status", "read_line"]


def _udp(bind):
    s = socket.socket(socket.AF_INET6 if ":" in bind[0] else socket.AF_INET, socket.SOCK_DGRAM)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
    s.bind(bind)
    return s


def query_status(address, *, timeout: float = 5.0) -> dict:
    """The status JSON of the server's status endpoint at ``address`` ("HOST:PORT" or (host, port))."""
    addr = parse_address(address, "status")
    with _udp(("127.0.0.1", 0)) as s:
        s.settimeout(timeout)
        s.sendto(b"status", addr)
        data, _ = s.recvfrom(1 << 20)
    return json.loads(data.decode())


class CueClient:
    """Sends datagrams to a `SetpointServer` and receives set-points.

    Parameters
    ----------
    server : "HOST:PORT" or (host, port)
        The server's listen address.
    bind : "HOST:PORT" or (host, port), keyword-only
        This client's address (default 127.0.0.1, any port; see `address`): give it to the server as ``send``
        to receive the set-points here.
    fmt : {"binary", "json"}, keyword-only
        Format of the datagrams sent.
    """

    def __init__(self, server, *, bind=("127.0.0.1", 0), fmt: str = "binary"):
        if fmt not in ("binary", "json"):
            raise ValueError(f"fmt: 'binary' or 'json'; got {fmt!r}")
        self.server = parse_address(server, "server")
        self.fmt = fmt
        self.sock = _udp(parse_address(bind, "bind"))
        self.seq = 0
        self._t = -math.inf

    @property
    def address(self):
        """(host, port) this client receives set-points on."""
        return self.sock.getsockname()[:2]

    def _send(self, kind, values, t, seq):
        self.seq = self.seq + 1 if seq is None else int(seq)
        if t is None:  # the wall clock, strictly increasing (the server drops a timestamp not after the last)
            t = max(time.time(), self._t + 1e-6)
        self._t = t
        enc = encode_input if self.fmt == "binary" else encode_input_json
        self.sock.sendto(enc(kind, self.seq, t, values), self.server)
        return self.seq

    def send_cue(self, f, w, *, t=None, seq=None) -> int:
        """Send specific force f (3,) m/s² and angular velocity ω (3,) rad/s (vehicle frame); returns the sequence."""
        return self._send("cue", np.concatenate([np.ravel(f), np.ravel(w)]), t, seq)

    def send_pose(self, pose, *, t=None, seq=None) -> int:
        """Send a pose in the family's native coordinates (`mechanism.forces.POSE_COLUMNS`); returns the sequence."""
        return self._send("pose", pose, t, seq)

    def send_measured(self, q, *, t=None, seq=None) -> int:
        """Send measured actuator positions q (n,) (m or rad); returns the sequence."""
        return self._send("measured", q, t, seq)

    def send_raw(self, data: bytes) -> None:
        """Send any bytes to the server (tests, fuzzing)."""
        self.sock.sendto(data, self.server)

    def recv_setpoint(self, timeout: float = 1.0):
        """The next set-point received, or None after ``timeout`` s; datagrams that are not set-points are skipped."""
        end = time.monotonic() + timeout
        while True:
            left = end - time.monotonic()
            if left <= 0:
                return None
            self.sock.settimeout(left)
            try:
                data, _ = self.sock.recvfrom(1 << 16)
            except TimeoutError:
                return None
            try:
                return decode_setpoint(data)
            except DatagramError:
                continue

    def drain(self) -> list[Setpoint]:
        """Every set-point already waiting on the socket (non-blocking)."""
        out = []
        self.sock.setblocking(False)
        try:
            while True:
                try:
                    data, _ = self.sock.recvfrom(1 << 16)
                except (BlockingIOError, InterruptedError):
                    break
                try:
                    out.append(decode_setpoint(data))
                except DatagramError:
                    pass
        finally:
            self.sock.setblocking(True)
        return out

    def close(self) -> None:
        """Close the socket."""
        self.sock.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class SimulatedHardware:
    """A first-order actuator per joint driven by set-points (module docstring).

    Parameters
    ----------
    q0 : array_like (n,)
        Initial actuator positions (m or rad), e.g. the server's ``stream.q_home``.
    bind : "HOST:PORT" or (host, port), keyword-only
        Where it receives set-points (default 127.0.0.1, any port; see `address`).
    tau : float, keyword-only
        Time constant (s) of q̇ = (q_set − q)/τ.
    reply_to : "HOST:PORT" or None, keyword-only
        The server's listen address to send measured positions to (None: no feedback).
    reply_every : int, keyword-only
        Send the measured positions once per this many set-points.

    Attributes
    ----------
    q : (n,) the integrated positions; received : list of `Setpoint` (in arrival order).
    """

    def __init__(self, q0, *, bind=("127.0.0.1", 0), tau: float = 0.02, reply_to=None, reply_every: int = 10):
        if not (math.isfinite(tau) and tau > 0):
            raise ValueError(f"tau: a positive time constant (s); got {tau!r}")
        self.q = np.array(q0, dtype=float)
        self.tau = float(tau)
        self.sock = _udp(parse_address(bind, "bind"))
        self.sock.settimeout(0.05)
        self.reply = None if reply_to is None else CueClient(reply_to)
        self.reply_every = max(1, int(reply_every))
        self.received: list[Setpoint] = []
        self.reply_errors = 0
        self._stop = threading.Event()
        self._thread = None
        self._target = self.q.copy()
        self._t = None

    @property
    def address(self):
        """(host, port) it receives set-points on."""
        return self.sock.getsockname()[:2]

    def _advance(self, now):
        if self._t is not None:
            a = 1.0 - math.exp(-(now - self._t) / self.tau)
            self.q += a * (self._target - self.q)
        self._t = now

    def _run(self):
        while not self._stop.is_set():
            try:
                data, _ = self.sock.recvfrom(1 << 16)
            except TimeoutError:
                self._advance(time.monotonic())
                continue
            except OSError:
                break
            try:
                sp = decode_setpoint(data)
            except DatagramError:
                continue
            self._advance(time.monotonic())
            self._target = sp.q
            self.received.append(sp)
            if self.reply is not None and len(self.received) % self.reply_every == 0:
                try:
                    self.reply.send_measured(self.q)
                except OSError:  # the server is gone or its buffer is full: the next reply tries again
                    self.reply_errors += 1

    def start(self) -> SimulatedHardware:
        """Run the receive-and-integrate loop in a daemon thread."""
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        """Stop the loop and close the sockets."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(5.0)
        self.sock.close()
        if self.reply is not None:
            self.reply.close()


def read_line(stream, timeout: float) -> str:
    """One line (text, with its newline) of a subprocess's pipe ``stream``, or what arrived within ``timeout`` s.

    Used to wait for `parallel-robots serve`'s "listening on HOST:PORT" line (its stderr) without blocking
    forever on a server that never starts.
    """
    import os
    import select
    import time

    end = time.monotonic() + timeout
    buf = b""
    while time.monotonic() < end:
        r, _, _ = select.select([stream], [], [], 0.5)
        if r:
            ch = os.read(stream.fileno(), 1)
            if not ch:
                break
            buf += ch
            if ch == b"\n":
                return buf.decode()
    return buf.decode()
