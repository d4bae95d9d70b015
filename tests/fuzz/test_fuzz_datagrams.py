"""10⁴ fuzzed datagrams to the set-point server: each is counted under the reason it is wrong and dropped, and the
server keeps serving (issue 19).

Every fuzzed datagram is invalid by construction, and the reason the server must give is known (the order
of the checks: format → kind → length → sequence → timestamp → age), so the test checks the count of every
reason, not only the total.  The sender waits for the server to have read each burst (the kernel's socket
buffer would otherwise drop datagrams on a busy machine and the counts would not add up).
"""

from __future__ import annotations

import json
import math
import random
import struct
import time

import numpy as np

import parallel_robots as pr
from parallel_robots.cueing.client import CueClient
from parallel_robots.cueing.server import DROP_REASONS, SetpointServer, encode_input, encode_input_json

N = 10_000
G = 9.80665
SEQ0 = 1000  # the sequence of the one valid datagram sent first (after one too old)


def _fuzzed(rng: random.Random, t0: float):
    """(datagram, reason) with t0 the timestamp of the last accepted datagram (sequence `SEQ0`)."""
    v = [rng.uniform(-20, 20) for _ in range(6)]
    fresh = rng.randint(SEQ0 + 1, 2**63)
    t_new = t0 + rng.uniform(1e-3, 1.0)
    good = encode_input("cue", fresh, t_new, v)
    kind = rng.randrange(14)
    if kind == 0:  # random bytes that cannot be read as either format
        while True:
            b = bytes(rng.randrange(256) for _ in range(rng.randrange(0, 120)))
            if not (b.startswith(b"PRCU") or b.startswith(b"{")):
                return b, "malformed"
    if kind == 1:  # a flipped bit in the magic
        b = bytearray(good)
        b[rng.randrange(4)] ^= 1 << rng.randrange(8)
        return bytes(b), "malformed"
    if kind == 2:  # another version
        b = bytearray(good)
        b[4] = rng.choice([0, 2, 3, 255])
        return bytes(b), "malformed"
    if kind == 3:  # an unknown kind code
        b = bytearray(good)
        b[5] = rng.choice([0, 4, 5, 17, 255])
        return bytes(b), "malformed"
    if kind == 4:  # truncated or padded: the length does not match the count
        if rng.random() < 0.5:
            return good[:rng.randrange(len(good))], "malformed"
        return good + bytes(rng.randrange(1, 17)), "malformed"
    if kind == 5:  # a count that is not the cue's 6 (and the length to match it)
        c = rng.choice([0, 1, 3, 5, 7, 12])
        return encode_input("cue", fresh, t_new, [1.0] * c), "malformed"
    if kind == 6:  # NaN or inf in the payload or the timestamp
        bad = rng.choice([math.nan, math.inf, -math.inf])
        if rng.random() < 0.3:
            return struct.pack("<4sBBHQd", b"PRCU", 1, 1, 6, fresh, bad) + np.array(v).tobytes(), "nonfinite"
        w = list(v)
        w[rng.randrange(6)] = bad
        return encode_input("cue", fresh, t_new, w), "nonfinite"
    if kind == 7:  # a replayed or older sequence
        return encode_input("cue", rng.randint(0, SEQ0), t_new, v), "out_of_order"
    if kind == 8:  # a newer sequence with a timestamp not after the last accepted one
        return encode_input("cue", fresh, t0 - rng.choice([0.0, 1e-6, 1.0, 1e6]), v), "stale"
    if kind == 9:  # from the future (beyond max_age)
        return encode_input("cue", fresh, t0 + rng.choice([100.0, 1e5, 1e300]), v), "future"
    if kind == 10:  # a pose datagram to a cue server (binary or JSON)
        enc = rng.choice([encode_input, encode_input_json])
        return enc("pose", fresh, t_new, v), "wrong_kind"
    if kind == 11:  # JSON: a broken document, a missing or extra field, a wrong type
        doc = json.loads(encode_input_json("cue", fresh, t_new, v))
        m = rng.randrange(7)
        if m == 0:
            s = json.dumps(doc)
            return s[:rng.randrange(1, len(s))].encode(), "malformed"
        if m == 1:
            doc.pop(rng.choice(list(doc)))
        elif m == 2:
            doc["extra"] = 1
        elif m == 3:
            doc["seq"] = rng.choice([True, -1, 2**64, "1001", 1001.0, None])
        elif m == 4:
            doc[rng.choice(["f", "w"])] = rng.choice([[1.0, 2.0], [1.0] * 4, "x", [None] * 3, [True] * 3, {}])
        elif m == 5:
            doc[rng.choice(["magic", "version", "kind"])] = rng.choice(["PRSP", 2, "flight", None, []])
        else:
            doc = rng.choice([[], 1, "cue", None])
        return json.dumps(doc).encode(), "malformed"
    if kind == 12:  # JSON with NaN or inf (Python's json writes them as NaN / Infinity)
        doc = json.loads(encode_input_json("cue", fresh, t_new, v))
        doc["f"][rng.randrange(3)] = rng.choice([math.nan, math.inf])
        return json.dumps(doc).encode(), "nonfinite"
    # empty, a set-point echoed back, or a huge datagram
    return rng.choice([b"", b"PRSP" + bytes(40), b"{" + bytes(rng.randrange(1, 60000))]), "malformed"


def test_fuzzed_datagrams_are_counted_by_reason_and_dropped_and_the_server_keeps_serving():
    client = CueClient(("127.0.0.1", 9))
    srv = SetpointServer(pr.default_hexapod(), listen="127.0.0.1:0", send=client.address, status=0, watchdog=600.0,
                         max_age=50.0)
    srv.start()
    client.server = srv.listen_address
    t0 = time.time()
    client.send_cue([0.0, 0.0, G], [0.0, 0.0, 0.0], seq=SEQ0 - 1, t=t0 - 100.0)  # older than max_age
    client.send_cue([0.0, 0.0, G], [0.0, 0.0, 0.0], seq=SEQ0, t=t0)
    assert _answer(client, SEQ0)
    rng = random.Random(19)
    expected = dict.fromkeys(DROP_REASONS, 0)
    expected["too_old"] = 1
    for i in range(N):
        data, reason = _fuzzed(rng, t0)
        expected[reason] += 1
        client.send_raw(data)
        if i % 50 == 49:  # wait until the server has read this burst
            assert _until(lambda n=i + 3: srv.counters["received"] >= n), srv.counters
    assert _until(lambda: srv.counters["received"] == N + 2)
    c = srv.status()["counters"]
    assert c["dropped"] == expected and sum(c["dropped"].values()) == N + 1
    assert c["accepted"] == 1 and c["internal_errors"] == 0
    assert all(expected[r] > 0 for r in DROP_REASONS)
    # it keeps serving: the next valid datagram is accepted and answered
    client.send_cue([1.0, 0.0, G], [0.0, 0.0, 0.1], seq=SEQ0 + 1, t=t0 + 1e-3)
    assert _answer(client, SEQ0 + 1)
    assert srv._thread.is_alive()
    summary = srv.stop()
    client.close()
    assert summary["counters"]["accepted"] == 2 and summary["state"] == "parked"


def _until(cond, timeout=60.0):
    end = time.monotonic() + timeout
    while not cond():
        if time.monotonic() > end:
            return False
        time.sleep(0.001)
    return True


def _answer(client, seq, timeout=30.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        sp = client.recv_setpoint(timeout=1.0)
        if sp is not None and sp.in_seq == seq:
            return True
    return False
