"""The real-time set-point server of a motion simulator (``parallel-robots serve``; issue 19).

`SetpointServer` receives cue or pose datagrams over UDP, runs the streaming washout + IK + feasibility
clamp (`cueing.stream.CueStream`: compiled, per sample) and sends actuator set-points (lengths or
crank angles and their rates) to a configured address at a fixed rate.  The datagram formats are in
docs/cueing.md ("The real-time server"); `encode_input`, `encode_input_json`, `decode_input`,
`encode_setpoint` and `decode_setpoint` are their one implementation.

Processing, in one thread:

* each valid input is processed at once (cueing step → IK → clamp → set-point sent), so the latency
  from datagram in to set-point out is one compiled step plus the socket calls;
* the output also runs at the fixed ``rate``: a period in which no input produced a set-point sends the
  last one again (state ``holding``, q̇ = 0);
* a malformed, wrong-kind, non-finite, out-of-order (sequence not increasing), stale (timestamp not after
  the last accepted one), too old or future (|now − t| > ``max_age``, on the wall clock) datagram is counted
  by reason (`DROP_REASONS`) and dropped;
* no valid input for ``watchdog`` seconds ramps the platform to its park pose (the home pose) along the
  segment from the current pose, on a quintic time law s(t) = 10τ³ − 15τ⁴ + 6τ⁵ whose duration keeps the
  actuator speed and acceleration within ``park_speed`` and ``park_accel`` (each ramp sample still goes
  through the clamp), state ``parking`` then ``parked``.  The sequence and timestamp checks restart then,
  so a restarted client is accepted; the next valid datagram once parked restarts the washout from rest
  (datagrams that arrive while parking are counted as ``ignored_parking``);
* `request_stop` (the CLI calls it on SIGINT and SIGTERM) and the end of ``duration`` park first, then
  return;
* measured actuator positions (kind ``measured``) are kept; at most every ``fk_period`` seconds the
  server runs the family's forward kinematics from the last solution (tracking FK) for the true pose;
* a status endpoint (UDP: any datagram to the status port gets one JSON reply) reports the counters,
  the state, the commanded and true pose, the set-point and latency statistics (`SetpointServer.status`).

Listening is restricted to loopback addresses unless ``allow_remote`` is given: the input port accepts
motion commands from anyone who can reach it, and the server has no authentication.  The set-point
destination may be any address (the hardware is often another host).
"""

from __future__ import annotations

import collections
import ipaddress
import json
import math
import select
import socket
import struct
import threading
import time

import numpy as np

from ..exceptions import InvalidInputError

__all__ = ["SetpointServer", "ServerError", "DatagramError", "Setpoint", "encode_input", "encode_input_json",
           "decode_input", "encode_setpoint", "decode_setpoint", "payload_length", "parse_address", "MAGIC_IN",
           "MAGIC_OUT", "VERSION", "KINDS", "STATES", "DROP_REASONS", "INPUT_HEADER", "SETPOINT_HEADER"]

MAGIC_IN = b"PRCU"  # input datagrams (cue, pose, measured)
MAGIC_OUT = b"PRSP"  # set-point datagrams
VERSION = 1
#: input kinds: name -> code of the binary header
KINDS = {"cue": 1, "pose": 2, "measured": 3}
_KIND_NAMES = {v: k for k, v in KINDS.items()}
#: server states, in the order of their code in the set-point header
STATES = ("running", "holding", "parking", "parked")
#: reasons a datagram is dropped (the keys of the ``dropped`` counters)
DROP_REASONS = ("malformed", "wrong_kind", "nonfinite", "out_of_order", "stale", "too_old", "future")
#: little-endian: magic (4 s), version (u8), kind (u8), count of f64 in the payload (u16), sequence (u64),
#: timestamp (f64, s on the sender's wall clock, `time.time`): 24 bytes, then count × f64
INPUT_HEADER = struct.Struct("<4sBBHQd")
#: little-endian: magic, version (u8), state (u8, `STATES`), n (u16), sequence (u64), timestamp (f64, s),
#: sequence of the last input applied (u64; 0: none yet): 32 bytes, then q (n × f64) and q̇ (n × f64)
SETPOINT_HEADER = struct.Struct("<4sBBHQdQ")
_MAX_DATAGRAM = 65507
_JSON_PAYLOAD = {"cue": ("f", "w"), "pose": ("pose",), "measured": ("q",)}

#: A decoded set-point: seq, t (s), in_seq, state (name), q (n,), qd (n,) (m, rad; m/s, rad/s).
Setpoint = collections.namedtuple("Setpoint", ["seq", "t", "in_seq", "state", "q", "qd"])


class ServerError(InvalidInputError):
    """A server option is wrong, or a socket cannot be opened; the message names which and why."""


class DatagramError(ValueError):
    """A datagram cannot be accepted; ``reason`` is one of `DROP_REASONS`."""

    def __init__(self, reason: str, message: str):
        super().__init__(message)
        self.reason = reason


# ----------------------------------------------------------------------------- datagram formats
def encode_input(kind: str, seq: int, t: float, values) -> bytes:
    """Binary input datagram (`INPUT_HEADER` + payload) of kind ``"cue"`` (f (3) m/s², ω (3) rad/s in the vehicle
    frame), ``"pose"`` (the family's native pose coordinates, `mechanism.forces.POSE_COLUMNS`) or ``"measured"``
    (q (n) m or rad)."""
    v = np.ascontiguousarray(values, dtype="<f8").ravel()
    return INPUT_HEADER.pack(MAGIC_IN, VERSION, KINDS[kind], v.size, int(seq), float(t)) + v.tobytes()


def encode_input_json(kind: str, seq: int, t: float, values) -> bytes:
    """JSON input datagram with the fields of the binary one (see docs/cueing.md); UTF-8."""
    v = [float(x) for x in np.ravel(values)]
    doc = {"magic": MAGIC_IN.decode(), "version": VERSION, "kind": kind, "seq": int(seq), "t": float(t)}
    if kind == "cue":
        doc["f"], doc["w"] = v[:3], v[3:]
    else:
        doc[_JSON_PAYLOAD[kind][0]] = v
    return json.dumps(doc).encode()


def _is_int(x):
    return isinstance(x, int) and not isinstance(x, bool)


def decode_input(data: bytes):
    """(kind, seq, t, values (k,)) of a binary or JSON input datagram.

    Raises
    ------
    DatagramError
        ``malformed`` (bad magic, version, kind, length or JSON) or ``nonfinite`` (NaN or inf in t or the values).
    """
    if len(data) >= 1 and data[:1] == b"{":
        try:
            doc = json.loads(data.decode("utf-8"))
        except (UnicodeDecodeError, ValueError, RecursionError):
            raise DatagramError("malformed", "not valid UTF-8 JSON") from None
        if not isinstance(doc, dict):
            raise DatagramError("malformed", "JSON datagram is not an object")
        if doc.get("magic") != MAGIC_IN.decode() or doc.get("version") != VERSION:
            raise DatagramError("malformed", "bad magic or version")
        kind = doc.get("kind")
        if not (isinstance(kind, str) and kind in KINDS):
            raise DatagramError("malformed", f"unknown kind {kind!r}")
        keys = {"magic", "version", "kind", "seq", "t", *_JSON_PAYLOAD[kind]}
        if set(doc) != keys:
            raise DatagramError("malformed", f"fields must be {sorted(keys)}")
        seq, t = doc["seq"], doc["t"]
        if not (_is_int(seq) and 0 <= seq < 2**64):
            raise DatagramError("malformed", "seq must be an integer in [0, 2^64)")
        if not (isinstance(t, int | float) and not isinstance(t, bool)):
            raise DatagramError("malformed", "t must be a number")
        vals = []  # the payload's numbers, then checked like the binary ones
        for k in _JSON_PAYLOAD[kind]:
            arr = doc[k]
            if not (isinstance(arr, list) and all(isinstance(x, int | float) and not isinstance(x, bool)
                                                  for x in arr)):
                raise DatagramError("malformed", f"{k} must be a list of numbers")
            if kind == "cue" and len(arr) != 3:
                raise DatagramError("malformed", f"{k} must have 3 numbers")
            vals.extend(arr)
        try:
            vals = [float(x) for x in vals]
            t = float(t)
        except OverflowError:
            raise DatagramError("nonfinite", "a number is too large for a float") from None
    else:
        if len(data) < INPUT_HEADER.size:
            raise DatagramError("malformed", f"{len(data)} bytes is shorter than the {INPUT_HEADER.size}-byte header")
        magic, version, code, count, seq, t = INPUT_HEADER.unpack_from(data)
        if magic != MAGIC_IN or version != VERSION:
            raise DatagramError("malformed", "bad magic or version")
        if code not in _KIND_NAMES:
            raise DatagramError("malformed", f"unknown kind code {code}")
        kind = _KIND_NAMES[code]
        if len(data) != INPUT_HEADER.size + 8 * count:
            raise DatagramError("malformed", f"length {len(data)} does not match count {count}")
        vals = struct.unpack_from(f"<{count}d", data, INPUT_HEADER.size)  # floats: cheaper than numpy here
    if not (math.isfinite(t) and all(map(math.isfinite, vals))):
        raise DatagramError("nonfinite", "NaN or inf in the timestamp or the values")
    return kind, int(seq), t, np.array(vals, dtype=float)


def encode_setpoint(seq: int, t: float, in_seq: int, state: str, q, qd) -> bytes:
    """Set-point datagram (`SETPOINT_HEADER` + q (n) + q̇ (n), little-endian f64)."""
    q = np.ascontiguousarray(q, dtype="<f8")
    qd = np.ascontiguousarray(qd, dtype="<f8")
    return (SETPOINT_HEADER.pack(MAGIC_OUT, VERSION, STATES.index(state), q.size, seq, t, in_seq) + q.tobytes()
            + qd.tobytes())


def decode_setpoint(data: bytes) -> Setpoint:
    """The `Setpoint` of a set-point datagram; `DatagramError` (``malformed``) if it is not one."""
    if len(data) < SETPOINT_HEADER.size:
        raise DatagramError("malformed", "shorter than the set-point header")
    magic, version, state, n, seq, t, in_seq = SETPOINT_HEADER.unpack_from(data)
    if magic != MAGIC_OUT or version != VERSION or state >= len(STATES) or len(data) != SETPOINT_HEADER.size + 16 * n:
        raise DatagramError("malformed", "not a set-point datagram of this version")
    v = np.frombuffer(data, dtype="<f8", offset=SETPOINT_HEADER.size)
    return Setpoint(seq, t, in_seq, STATES[state], v[:n].copy(), v[n:].copy())


def payload_length(kind: str, mech) -> int:
    """Number of f64 in the payload of ``kind`` for robot ``mech``: cue 6, pose the native coordinates, measured n."""
    from ..mechanism.forces import POSE_COLUMNS

    if kind == "cue":
        return 6
    if kind == "pose":
        return len(POSE_COLUMNS[mech.pose_space.label])
    return mech.n_actuators


def parse_address(text, name: str, *, default_host: str = "127.0.0.1") -> tuple[str, int]:
    """(host, port) of ``"HOST:PORT"``, ``":PORT"`` or ``"PORT"`` (port 0..65535); `ServerError` names ``name``."""
    if isinstance(text, tuple | list) and len(text) == 2:
        host, port = str(text[0]), text[1]
    else:
        s = str(text).strip()
        host, _, port = s.rpartition(":")
        host = host.strip("[]") or default_host
    try:
        port = int(port)
    except (TypeError, ValueError):
        raise ServerError(f"{name}: expected HOST:PORT with an integer port; got {text!r}") from None
    if not 0 <= port <= 65535:
        raise ServerError(f"{name}: the port must be in 0..65535; got {port}")
    return host, port


def _is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def _quintic(tau):
    """s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ on [0, 1] (rest to rest; peak ds/dτ 15/8, peak |d²s/dτ²| 10/√3)."""
    tau = min(max(tau, 0.0), 1.0)
    return tau**3 * (10.0 + tau * (-15.0 + 6.0 * tau))


def _stats_us(samples) -> dict:
    if not samples:
        return {"n": 0, "p50": None, "p99": None, "max": None}
    a = np.asarray(samples) * 1e6
    return {"n": int(a.size), "p50": float(np.percentile(a, 50)), "p99": float(np.percentile(a, 99)),
            "max": float(a.max())}


# ----------------------------------------------------------------------------- the server
class SetpointServer:
    """UDP set-point server on any robot of the mechanism protocol (module docstring).

    Parameters
    ----------
    robot : model or Mechanism, optional
        Default: the embedded hexapod.  Its family needs a compiled feasibility test (`cueing.stream`).
    listen : "HOST:PORT" or (host, port), keyword-only
        Input address (default 127.0.0.1:9870; port 0: any free port, see `listen_address`).
    send : "HOST:PORT" or (host, port), keyword-only
        Where set-points go (default 127.0.0.1:9871).
    rate : float, keyword-only
        Output rate (Hz, default 1000); also the sample rate the washout is discretised at.
    washout : WashoutParams, dict or None, keyword-only
        The ``[washout]`` parameters (`cueing.washout`) of the classical washout.
    algorithm : {"classical", "mpc"}, keyword-only
        The cueing of cue datagrams: the classical washout of the compiled stream (default), or the MPC washout
        (`cueing.mpc.MPCWashout`, discretised at the output period) whose cue pose then goes through the
        stream's compiled feasibility clamp like a pose datagram (so every set-point stays feasible).  Its QP
        statuses are counted (``counters["qp"]``).  ``mpc`` only with ``input="cue"``.
    mpc : MPCParams, dict or None, keyword-only
        The ``[mpc]`` parameters (`cueing.mpc`) of ``algorithm="mpc"``.
    input : {"cue", "pose"}, keyword-only
        What the input datagrams carry (measured datagrams are accepted in both).
    watchdog : float, keyword-only
        Seconds without a valid datagram before the platform parks (default 0.5).
    status : int or "HOST:PORT" or None, keyword-only
        Status port (on the listen host; 0: any free port) or None for none.
    max_age : float, keyword-only
        Largest |now − t| (s, wall clock) of an accepted datagram (default 0.5).
    allow_remote : bool, keyword-only
        Allow a non-loopback listen address.
    accel_limits : None, float or (n,), keyword-only
        Actuator acceleration limit of the stream (`CueStream`).
    park_speed, park_accel : None, float or (n,), keyword-only
        Actuator speed (m/s, rad/s) and acceleration (m/s², rad/s²) of the park ramp; default half the
        actuator speed limit (0.05 m/s or 0.25 rad/s without one) and 4 × that per second.
    park_min_time : float, keyword-only
        Shortest park ramp (s, default 0.5).
    fk_period : float, keyword-only
        Least time between two tracking FK solves (s, default 0.02).
    log : callable(str) or None, keyword-only
        Receives one line at each state change (the CLI prints them on stderr).
    """

    def __init__(self, robot=None, *, listen="127.0.0.1:9870", send="127.0.0.1:9871", rate: float = 1000.0,
                 washout=None, input: str = "cue", algorithm: str = "classical", mpc=None, watchdog: float = 0.5,
                 status=None, max_age: float = 0.5,
                 allow_remote: bool = False, accel_limits=None, park_speed=None, park_accel=None,
                 park_min_time: float = 0.5, fk_period: float = 0.02, log=None):
        from ..mechanism import as_mechanism
        from .stream import HELD, CueStream

        if robot is None:
            from ..model import default_hexapod

            robot = default_hexapod()
        self.listen = parse_address(listen, "listen")
        self.send_to = parse_address(send, "send")
        if not allow_remote and not _is_loopback(self.listen[0]):
            raise ServerError(f"listen: {self.listen[0]} is not a loopback address; the input port takes motion "
                              "commands without authentication, so pass allow_remote (--allow-remote) to listen on "
                              "another interface")
        if self.send_to[1] == 0:
            raise ServerError("send: the destination port must be in 1..65535; got 0")
        self.status_addr = None
        if status is not None:
            self.status_addr = (self.listen[0], parse_address(status, "status")[1]) if _is_int(status) or \
                str(status).isdigit() else parse_address(status, "status")
        for name, v, lo, hi in (("rate", rate, 1.0, 20000.0), ("watchdog", watchdog, 1e-3, 3600.0),
                                ("max_age", max_age, 1e-3, 1e6), ("park_min_time", park_min_time, 0.0, 3600.0),
                                ("fk_period", fk_period, 0.0, 3600.0)):
            if not (isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) and lo <= v <= hi):
                raise ServerError(f"{name}: must be a number in [{lo:g}, {hi:g}]; got {v!r}")
        if input not in ("cue", "pose"):
            raise ServerError(f"input: must be 'cue' or 'pose'; got {input!r}")
        if algorithm not in ("classical", "mpc"):
            raise ServerError(f"algorithm: must be 'classical' or 'mpc'; got {algorithm!r}")
        if algorithm == "mpc" and input != "cue":
            raise ServerError("algorithm: the MPC washout cues cue datagrams; pose datagrams have no washout "
                              "(use input='cue' or algorithm='classical')")
        if mpc is not None and algorithm != "mpc":
            raise ServerError("mpc: [mpc] parameters are for algorithm='mpc' (they would be ignored)")
        self.mech = mech = as_mechanism(robot)
        self.rate = float(rate)
        self.period = 1.0 / self.rate
        self.input = input
        self.watchdog = float(watchdog)
        self.max_age = float(max_age)
        self.park_min_time = float(park_min_time)
        self.fk_period = float(fk_period)
        self.log = log
        self.stream = CueStream(mech, washout, self.period, accel_limits=accel_limits)
        self._held = HELD
        self.algorithm = algorithm
        self.mpc = None
        if algorithm == "mpc":
            from ._qp import QP_STATUS
            from .clamp import requested_poses
            from .mpc import MPCWashout

            self.mpc = MPCWashout(mech, mpc, self.period)
            self._qp_status, self._requested_poses = QP_STATUS, requested_poses
        n = self.n = mech.n_actuators
        rl = np.asarray(mech.rate_limits, dtype=float)
        fallback = 0.05 if mech.actuator_kind == "prismatic" else 0.25
        v_def = np.where(np.isfinite(rl) & (rl > 0), 0.5 * rl, fallback)
        self.park_speed = self._positive(park_speed, v_def, "park_speed")
        self.park_accel = self._positive(park_accel, 4.0 * self.park_speed, "park_accel")
        if np.any(self.park_speed > np.where(np.isfinite(rl) & (rl > 0), rl, np.inf)):
            raise ServerError(f"park_speed: must not exceed the actuator speed limit {rl.tolist()}")
        self._n_in = payload_length(input, mech)
        self._n_meas = n
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._sock_in = self._sock_out = self._sock_status = None
        self._reset_counters()
        # warm the compiled step (first use compiles), then back to home at rest
        self.stream.step_cue(np.array([0.0, 0.0, 9.80665]), np.zeros(3))
        if self.mpc is not None:
            self._cue_mpc(np.array([0.0, 0.0, 9.80665, 0.0, 0.0, 0.0]))
            self.mpc.reset()
            self.counters["qp"] = dict.fromkeys(self.counters["qp"], 0)
        self.stream.reset()

    def _positive(self, v, default, name):
        if v is None:
            return np.asarray(default, dtype=float)
        a = np.broadcast_to(np.asarray(v, dtype=float), (self.n,)) if np.ndim(v) == 0 else np.asarray(v, float)
        if a.shape != (self.n,) or not np.all(np.isfinite(a) & (a > 0)):
            raise ServerError(f"{name}: a positive number or {self.n} of them; got {v!r}")
        return a.copy()

    def _reset_counters(self):
        self.counters = {"received": 0, "accepted": 0, "dropped": dict.fromkeys(DROP_REASONS, 0), "sent": 0,
                         "clamped": 0, "exceeded": 0, "ignored_parking": 0, "measured": 0, "status_requests": 0,
                         "missed_ticks": 0,
                         "watchdog_trips": 0, "internal_errors": 0, "loops": 0}
        if getattr(self, "mpc", None) is not None:
            self.counters["qp"] = dict.fromkeys(self._qp_status, 0)
        self.state = "parked"  # at home, at rest, until the first valid input
        self._seq_out = 0
        self._in_seq = 0
        self._last = {}  # channel ("command", "measured") -> (last accepted sequence, timestamp)
        self._last_valid = None  # perf_counter time of the last valid cue or pose
        self._last_input_emit = -math.inf  # perf_counter time of the last set-point an input produced
        self._q = self.stream.q_home.copy()
        self._qd = np.zeros(self.n)
        self._lat = collections.deque(maxlen=20000)
        self._periods = collections.deque(maxlen=20000)
        self._last_tick_sent = None
        self._park = None
        self._meas = None
        self._meas_t = None
        self._true = None
        self._fk_t = -math.inf
        self._t0 = time.perf_counter()
        self.park_durations = []
        self._park_failed = False

    # ------------------------------------------------------------------ sockets
    def open(self) -> None:
        """Bind the input (and status) sockets; `listen_address` then holds the real port."""
        if self._sock_in is not None:
            return
        fam = socket.AF_INET6 if ":" in self.listen[0] else socket.AF_INET
        try:
            s = socket.socket(fam, socket.SOCK_DGRAM)
            s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
            s.bind(self.listen)
            s.setblocking(False)
            self._sock_in = s
            if self.status_addr is not None:
                st = socket.socket(fam, socket.SOCK_DGRAM)
                st.bind(self.status_addr)
                st.setblocking(False)
                self._sock_status = st
            fo = socket.AF_INET6 if ":" in self.send_to[0] else socket.AF_INET
            self._sock_out = socket.socket(fo, socket.SOCK_DGRAM)
            self._sock_out.setblocking(False)
        except OSError as exc:
            self.close()
            raise ServerError(f"listen/status: cannot open {self.listen[0]}:{self.listen[1]} "
                              f"(status {self.status_addr}): {exc.strerror or exc}") from None

    def close(self) -> None:
        """Close the sockets."""
        for s in (self._sock_in, self._sock_out, self._sock_status):
            if s is not None:
                s.close()
        self._sock_in = self._sock_out = self._sock_status = None

    @property
    def listen_address(self):
        """(host, port) the input socket is bound to."""
        return self._sock_in.getsockname()[:2] if self._sock_in is not None else self.listen

    @property
    def status_address(self):
        """(host, port) of the status endpoint, or None."""
        return self._sock_status.getsockname()[:2] if self._sock_status is not None else None

    def __enter__(self):
        self.open()
        return self

    def __exit__(self, *exc):
        self.close()

    # ------------------------------------------------------------------ control
    def request_stop(self) -> None:
        """Park, then return from `serve` (safe from a signal handler or another thread)."""
        self._stop.set()

    def start(self, duration=None) -> threading.Thread:
        """Run `serve` in a daemon thread (tests, in-process use); `stop` parks and joins."""
        self.open()
        self._thread = threading.Thread(target=self._serve_safely, args=(duration,), daemon=True)
        self._thread.start()
        return self._thread

    def _serve_safely(self, duration):
        try:
            self.summary = self.serve(duration)
        except BaseException as exc:  # noqa: BLE001 - kept for stop(), which raises it in the caller's thread
            self.error = exc

    def stop(self, timeout: float = 60.0) -> dict:
        """`request_stop`, wait for the serving thread and close the sockets; returns its summary."""
        self.request_stop()
        thread = getattr(self, "_thread", None)
        if thread is None:
            raise ServerError("stop: the server was not started (start() runs it in a thread)")
        thread.join(timeout)
        if not thread.is_alive():
            self.close()
        if getattr(self, "error", None) is not None:
            raise self.error
        return getattr(self, "summary", None)

    def _say(self, msg):
        if self.log is not None:
            self.log(msg)

    def _set_state(self, s, why=""):
        """Change to state ``s`` and log it (parking and parked; running ↔ holding are not logged)."""
        if s != self.state:
            self.state = s
            self._say(f"{s}{': ' + why if why else ''}")

    # ------------------------------------------------------------------ input
    def _accept(self, data, t_recv):
        c = self.counters
        c["received"] += 1
        try:
            kind, seq, t, v = decode_input(data)
            if kind != "measured" and kind != self.input:
                raise DatagramError("wrong_kind", f"a {kind} datagram; serving {self.input}")
            need = self._n_meas if kind == "measured" else self._n_in
            if v.size != need:
                raise DatagramError("malformed", f"{v.size} values; a {kind} datagram needs {need}")
            ch = "measured" if kind == "measured" else "command"  # two senders, two sequences
            last_seq, last_t = self._last.get(ch, (None, None))
            if last_seq is not None and seq <= last_seq:
                raise DatagramError("out_of_order", f"sequence {seq} ≤ {last_seq}")
            if last_t is not None and t <= last_t:
                raise DatagramError("stale", "timestamp not after the last accepted one")
            age = time.time() - t
            if age > self.max_age:
                raise DatagramError("too_old", f"{age:.3g} s old")
            if age < -self.max_age:
                raise DatagramError("future", f"{-age:.3g} s in the future")
            if kind == "pose":
                p, R = self._embedded(v)
        except DatagramError as exc:
            c["dropped"][exc.reason] += 1
            return
        self._last[ch] = (seq, t)
        if kind == "measured":
            c["measured"] += 1
            self._meas, self._meas_t = v, t_recv
            return
        self._last_valid = t_recv
        if self.state == "parking":
            c["ignored_parking"] += 1
            return
        if self.state == "parked":
            self.stream.reset(to_home=False)
            if self.mpc is not None:
                self.mpc.reset()
            self._say("running: inputs received")
        c["accepted"] += 1
        if kind == "cue" and self.mpc is not None:
            q, qd, st = self._cue_mpc(v)
        elif kind == "cue":
            q, qd, st = self.stream.step_cue(v[:3], v[3:])
        else:
            q, qd, st = self.stream.step_pose(p, R)
        c["clamped"] += st == 1
        c["exceeded"] += bool(self.stream.state.exceeded[0] > 0.0)  # no pose of the segment met the efforts
        self._in_seq = seq
        self.state = "running"
        self._emit(q, qd)
        self._last_input_emit = t1 = time.perf_counter()
        self._lat.append(t1 - t_recv)

    def _cue_mpc(self, v):
        """One MPC update of the cue v = (f, ω) (6,), its cue pose through the stream's clamp → (q, q̇, status).

        A non-finite cue holds the last set-point (status `stream.HELD`), as the classical stream does."""
        if not np.all(np.isfinite(v)):
            q, qd = self.stream.hold()
            return q, qd, self._held
        X, _, _, qs, _ = self.mpc.step(v[:3], v[3:])
        self.counters["qp"][self._qp_status[qs]] += 1
        p, R = self._requested_poses(self.mech, X[None, :3], X[None, 3:])
        return self.stream.step_pose(p[0], R[0])

    def _embedded(self, v):
        from ..spatial import so3

        lab = self.mech.pose_space.label
        if lab == "SE(3)":
            return v[:3].copy(), so3.exp(v[3:6])
        if lab == "SO(3)":
            return np.zeros(3), so3.exp(v[:3])
        if lab == "SE(2)":
            c, s = math.cos(v[2]), math.sin(v[2])
            return np.array([v[0], v[1], 0.0]), np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        return v[:3].copy(), np.eye(3)

    def _emit(self, q, qd):
        self._q, self._qd = q, qd
        self._seq_out += 1
        msg = encode_setpoint(self._seq_out, time.time(), self._in_seq, self.state, q, qd)
        try:
            self._sock_out.sendto(msg, self.send_to)
            self.counters["sent"] += 1
        except OSError:  # a full buffer or an unreachable port: the next period sends again
            self.counters.setdefault("send_errors", 0)
            self.counters["send_errors"] += 1

    # ------------------------------------------------------------------ park
    def _start_park(self, why):
        from ..spatial import so3

        st = self.stream.state
        p0, R0 = st.p.copy(), st.R.copy()
        ph, Rh = self.mech.home_embedded
        w = so3.log(R0.T @ Rh)
        # |dq/ds| along the segment, sampled (the IK is nonlinear in s), with a 25 % margin
        s = np.linspace(0.0, 1.0, 33)
        qs = []
        for si in s:
            q, ok = self.mech.joints_at(p0 + si * (ph - p0), R0 @ so3.exp(si * w))
            qs.append(q if ok else self._q)
        qs = np.array(qs)
        slope = 1.25 * np.max(np.abs(np.diff(qs, axis=0)), axis=0) * (s.size - 1)
        curv = 1.25 * np.max(np.abs(np.diff(qs, 2, axis=0)), axis=0) * (s.size - 1) ** 2
        T = max(self.park_min_time, float(np.max(1.875 * slope / self.park_speed)),
                float(np.max(np.sqrt((5.7735 * slope + 3.52 * curv) / self.park_accel))))
        k = max(1, int(math.ceil(T * self.rate)))
        self._park_failed = False
        self._park = {"p0": p0, "R0": R0, "p1": ph, "w": w, "k": 0, "K": k, "why": why}
        self.park_durations.append(k * self.period)
        self._set_state("parking", f"{why}; ramp of {k * self.period:.3g} s to the park pose")

    def _park_tick(self):
        from ..spatial import so3

        pk = self._park
        pk["k"] += 1
        s = _quintic(pk["k"] / pk["K"])
        p = pk["p0"] + s * (pk["p1"] - pk["p0"])
        R = pk["R0"] @ so3.exp(s * pk["w"])
        q, qd, _ = self.stream.step_pose(p, R)
        if pk["k"] >= pk["K"] and np.allclose(q, self.stream.q_home, rtol=0.0, atol=1e-9):
            self._set_state("parked", "at the park pose")
            self._park = None
            self.stream.reset()
            q, qd = self.stream.q_home.copy(), np.zeros(self.n)
        elif pk["k"] >= 4 * pk["K"] + int(self.rate):  # the clamp could not follow the ramp: hold where it is
            self._park = None
            self._park_failed = True
            self._set_state("holding", "the park ramp was clamped and did not reach the park pose")
        return q, qd

    # ------------------------------------------------------------------ output tick
    def _tick(self, now):
        if self._last_tick_sent is not None:
            self._periods.append(now - self._last_tick_sent)
        self._last_tick_sent = now
        idle = self._last_valid is None or now - self._last_valid > self.watchdog
        if self.state in ("running", "holding") and (idle or self._stop.is_set()):
            why = "stop requested" if self._stop.is_set() else f"watchdog: no valid datagram for {self.watchdog:g} s"
            self.counters["watchdog_trips"] += not self._stop.is_set()
            self._last.pop("command", None)  # a restarted client is accepted once parked
            self._start_park(why)
        if self.state == "parking":
            q, qd = self._park_tick()
        elif now - self._last_input_emit < 1.5 * self.period:
            return  # an input produced a set-point within this period (inputs at the rate: no extra set-point)
        else:
            if self.state == "running" and now - self._last_valid > 2.0 * self.period:
                self.state = "holding"
            q, qd = self.stream.hold()
        self._emit(q, qd)

    def _track_fk(self, now):
        if self._meas is None or now - self._fk_t < self.fk_period:
            return
        self._fk_t = now
        m = self.mech
        guess = self._true["native"] if self._true is not None and self._true["converged"] else \
            m.pose_space.from_embedded(self.stream.state.p, self.stream.state.R)
        try:
            r = m.forward_kinematics(self._meas, guess=guess)
        except (ValueError, ArithmeticError) as exc:
            self._true = {"converged": False, "status": f"error: {exc}", "native": None, "p": None, "R": None}
            return
        if hasattr(r, "position"):
            p, R = np.asarray(r.position), np.asarray(r.rotation)
            native = (p, R) if m.pose_space.label == "SE(3)" else m.pose_space.from_embedded(p, R)
        else:
            native = r.pose
            p, R = m.pose_space.to_embedded(native)
        ok = bool(getattr(r, "converged", True))
        self._true = {"converged": ok, "status": str(getattr(r, "status", "")), "native": native, "p": p, "R": R,
                      "q": self._meas.copy()}

    def _pose_json(self, p, R):
        from ..mechanism.forces import POSE_COLUMNS
        from ..spatial import so3

        lab = self.mech.pose_space.label
        rv = so3.log(np.asarray(R))
        vals = {"SE(3)": [*p, *rv], "SO(3)": list(rv), "SE(2)": [p[0], p[1], math.atan2(R[1][0], R[0][0])],
                "R3": list(p)}[lab]
        return dict(zip(POSE_COLUMNS[lab], (float(x) for x in vals), strict=True))

    def status(self) -> dict:
        """The status JSON (counters, state, poses, set-point, latency and period statistics; docs/cueing.md)."""
        with self._lock:
            st = self.stream.state
            c = json.loads(json.dumps(self.counters))
            per = np.asarray(self._periods)
            ps = _stats_us(list(per))
            ps["jitter_p99_minus_p50"] = None if per.size == 0 else ps["p99"] - ps["p50"]
            true = None
            if self._true is not None and self._true.get("p") is not None:
                true = {"pose": self._pose_json(self._true["p"], self._true["R"]),
                        "converged": self._true["converged"], "status": self._true["status"],
                        "tracking_error": [float(x) for x in self._true["q"] - self._q]}
            elif self._true is not None:
                true = {"pose": None, "converged": False, "status": self._true["status"]}
            return {"state": self.state, "counters": c, "robot": str(getattr(self.mech.model, "name", "")),
                    "architecture": self.mech.architecture, "input": self.input, "algorithm": self.algorithm,
                    "rate_hz": self.rate,
                    "listen": list(self.listen_address), "send": list(self.send_to),
                    "pose": self._pose_json(st.p, st.R), "setpoint": {"seq": self._seq_out, "in_seq": self._in_seq,
                                                                     "q": self._q.tolist(), "qd": self._qd.tolist()},
                    "true_pose": true, "latency_us": _stats_us(list(self._lat)), "period_us": ps,
                    "park_duration_s": self.park_durations[-1] if self.park_durations else None,
                    "uptime_s": time.perf_counter() - self._t0, "cpu_s": time.process_time()}

    # ------------------------------------------------------------------ loop
    def serve(self, duration=None) -> dict:
        """Serve until `request_stop` or ``duration`` seconds, then park; returns the final `status`."""
        if duration is not None and not (isinstance(duration, int | float) and math.isfinite(duration)
                                         and duration > 0):
            raise ServerError(f"duration: a positive number of seconds; got {duration!r}")
        self.open()
        socks = [self._sock_in] + ([self._sock_status] if self._sock_status is not None else [])
        t_start = time.perf_counter()
        next_tick = t_start + self.period
        while True:
            now = time.perf_counter()
            if duration is not None and now - t_start >= duration:
                self._stop.set()
            if self._stop.is_set() and (self.state == "parked" or self._park_failed):
                break
            self.counters["loops"] += 1
            r, _, _ = select.select(socks, [], [], max(0.0, next_tick - now))
            for s in r:
                while True:
                    try:
                        data, addr = s.recvfrom(_MAX_DATAGRAM + 1)
                    except (BlockingIOError, InterruptedError):
                        break
                    except OSError:  # e.g. ICMP port unreachable reported on a UDP socket
                        break
                    t_recv = time.perf_counter()
                    with self._lock:
                        if s is self._sock_in:
                            try:
                                self._accept(data, t_recv)
                            except Exception as exc:  # noqa: BLE001 - a bug must not stop the platform
                                self.counters["internal_errors"] += 1
                                self._say(f"internal error on a datagram (dropped, counted): {exc!r}")
                        else:
                            self.counters["status_requests"] += 1
                    if s is self._sock_status:
                        try:
                            s.sendto(json.dumps(self.status(), allow_nan=False).encode(), addr)
                        except OSError:
                            pass
            now = time.perf_counter()
            if now >= next_tick:
                with self._lock:
                    self._tick(now)
                    self._track_fk(now)
                next_tick += self.period
                if next_tick < now:  # late by more than a period: skip the missed ticks
                    missed = int((now - next_tick) / self.period) + 1
                    self.counters["missed_ticks"] += missed
                    next_tick += missed * self.period
        return self.status()

