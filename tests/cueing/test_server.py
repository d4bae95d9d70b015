"""The real-time set-point server on loopback (issue 19): formats, a 1 kHz client, the watchdog park, SIGTERM.

Every test binds 127.0.0.1 on free ports, runs for a bounded time and waits with generous timeouts; no
test asserts a duration (the latency and jitter are measured in benchmarks/server.py).  The issue's 10 s
client run is the benchmark's; the suite runs 2 s of it.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import parallel_robots as pr
from parallel_robots.cueing.client import CueClient, SimulatedHardware, query_status
from parallel_robots.cueing.server import (
    DatagramError,
    ServerError,
    SetpointServer,
    decode_input,
    decode_setpoint,
    encode_input,
    encode_input_json,
    encode_setpoint,
)

ROOT = Path(__file__).resolve().parents[2]
SG = pr.default_hexapod()
G = 9.80665


def _wait(cond, timeout=60.0):
    end = time.monotonic() + timeout
    while not cond():
        if time.monotonic() > end:
            return False
        time.sleep(0.01)
    return True


def _contiguous(sps):
    s = [sp.seq for sp in sps]
    return s == list(range(s[0], s[0] + len(s)))


def test_datagram_formats_round_trip_and_name_what_is_wrong():
    v = np.array([1.0, -2.0, G, 0.1, -0.2, 0.3])
    for enc in (encode_input, encode_input_json):
        kind, seq, t, vals = decode_input(enc("cue", 7, 123.5, v))
        assert (kind, seq, t) == ("cue", 7, 123.5) and np.array_equal(vals, v)
    sp = decode_setpoint(encode_setpoint(3, 9.0, 7, "parking", v, -v))
    assert sp.seq == 3 and sp.in_seq == 7 and sp.state == "parking" and np.array_equal(sp.q, v)
    assert np.array_equal(sp.qd, -v)
    cases = [(b"", "malformed"), (b"XXXX" + encode_input("cue", 1, 1.0, v)[4:], "malformed"),
             (encode_input("cue", 1, 1.0, v)[:-1], "malformed"), (encode_input("cue", 1, np.nan, v), "nonfinite"),
             (encode_input("cue", 1, 1.0, [np.inf] * 6), "nonfinite"), (b'{"magic": "PRCU"', "malformed"),
             (encode_input_json("cue", 1, 1.0, v).replace(b'"seq": 1', b'"seq": true'), "malformed")]
    for data, reason in cases:
        with pytest.raises(DatagramError) as e:
            decode_input(data)
        assert e.value.reason == reason, data
    with pytest.raises(ServerError, match="not a loopback address"):
        SetpointServer(SG, listen="192.0.2.1:0")
    with pytest.raises(ServerError, match="rate"):
        SetpointServer(SG, rate=0.0)


def test_a_1khz_client_gets_every_set_point_in_order():
    """2 s at 1 kHz, binary and JSON alternately: every input accepted and answered, no set-point lost or
    out of order, the status endpoint answers, and the stop parks at home."""
    client = CueClient(("127.0.0.1", 9))
    srv = SetpointServer(SG, listen="127.0.0.1:0", send=client.address, status=0, watchdog=5.0, max_age=30.0)
    srv.start()
    client.server = srv.listen_address
    got, sent = [], 0
    t0 = time.perf_counter()
    nxt = t0
    mid = None
    while (now := time.perf_counter()) - t0 < 2.0:
        if now >= nxt:
            nxt += 1e-3
            client.fmt = "json" if sent % 2 else "binary"
            tt = now - t0
            client.send_cue([2.0 * np.sin(3.0 * tt), 1.0 * np.sin(2.0 * tt), G], [0.0, 0.0, 0.3 * np.sin(tt)])
            sent += 1
            if sent == 1000:
                mid = query_status(srv.status_address)
        else:
            got += client.drain()
            time.sleep(min(2e-4, max(0.0, nxt - time.perf_counter())))
    summary = srv.stop()
    assert _wait(lambda: (got.extend(client.drain()) or len(got)) >= summary["counters"]["sent"], 30.0)
    client.close()
    c = summary["counters"]
    assert c["received"] == c["accepted"] == sent and sum(c["dropped"].values()) == 0
    assert len(got) == c["sent"] and _contiguous(got) and got[0].seq == 1  # none lost, none out of order
    answered = [sp.in_seq for sp in got]
    assert set(range(1, sent + 1)) <= set(answered) and answered == sorted(answered)
    assert mid["counters"]["accepted"] >= 1 and mid["state"] in ("running", "holding")
    assert summary["state"] == "parked" and got[-1].state == "parked"
    assert np.allclose(got[-1].q, srv.stream.q_home, atol=1e-12) and not np.any(got[-1].qd)
    assert max(np.max(np.abs(sp.q - srv.stream.q_home)) for sp in got) > 1e-3  # the platform did move


def test_a_stopped_client_triggers_a_smooth_park_within_the_stated_time():
    hw = SimulatedHardware(np.zeros(6), tau=0.01)
    srv = SetpointServer(SG, listen="127.0.0.1:0", send=hw.address, status=0, watchdog=0.3, max_age=30.0)
    hw.q[:] = srv.stream.q_home
    srv.open()
    hw.reply = CueClient(srv.listen_address)  # measured positions back: tracking FK
    hw.start()
    srv.start()
    client = CueClient(srv.listen_address)
    for _ in range(400):  # a sustained surge and roll, 0.8 s at 500 Hz; then the client stops
        client.send_cue([4.0, -2.0, G], [0.2, 0.0, 0.0])
        time.sleep(0.002)
    client.close()
    assert _wait(lambda: any(sp.state == "parked" for sp in hw.received[400:]), 60.0)
    st = srv.status()
    assert _wait(lambda: srv.status()["true_pose"] is not None and srv.status()["true_pose"]["converged"], 30.0)
    true = srv.status()["true_pose"]
    srv.stop()
    hw.stop()
    sps = list(hw.received)
    assert _contiguous(sps)
    states = [sp.state for sp in sps]
    first = states.index("parking")
    last = first + states[first:].index("parked")
    park = sps[first - 1:last + 1]  # from the last held set-point to the first parked one
    q = np.array([sp.q for sp in park])
    dt = srv.period
    assert np.max(np.abs(q[0] - srv.stream.q_home)) > 5e-3  # it parks from away
    assert np.all(np.abs(np.diff(q, axis=0)) <= srv.park_speed * dt * (1 + 1e-9))
    assert np.all(np.abs(np.diff(q, 2, axis=0)) <= srv.park_accel * dt * dt * (1 + 1e-9))
    assert last - first <= round(st["park_duration_s"] * srv.rate) + 1  # within the stated time (in samples)
    assert np.allclose(sps[last].q, srv.stream.q_home, atol=1e-9)
    assert st["counters"]["watchdog_trips"] == 1 and st["state"] == "parked"
    p_home, _ = srv.mech.home_embedded
    assert np.allclose([true["pose"][k] for k in ("x", "y", "z")], p_home, atol=1e-3)


def _readline(stream, timeout):
    from parallel_robots.cueing.client import read_line

    return read_line(stream, timeout)


def test_sigterm_parks_then_exits_0():
    # compile (or load) the default hexapod's stream kernels here first, so that the subprocess loads them from
    # numba's disk cache instead of compiling them a second time (~10 s of CPU on a cold cache)
    from parallel_robots.cueing.stream import CueStream

    s = CueStream(pr.default_hexapod())
    s.step_cue(np.array([0.0, 0.0, G]), np.zeros(3))
    s.step_pose(*s.mech.home_embedded)  # the park ramp's entry point (and the hold's)
    client = CueClient(("127.0.0.1", 9))
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src") + os.pathsep + os.environ.get("PYTHONPATH", "")}
    proc = subprocess.Popen([sys.executable, "-m", "parallel_robots.cli", "serve", "--listen", "127.0.0.1:0",
                             "--send", f"127.0.0.1:{client.address[1]}", "--watchdog", "10", "--max-age", "30",
                             "--duration", "300"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    try:
        line = ""
        end = time.monotonic() + 180.0
        while "listening on" not in line and time.monotonic() < end and proc.poll() is None:
            line = _readline(proc.stderr, 5.0)
        assert "listening on" in line, line
        port = int(line.split("listening on ")[1].split()[0].rsplit(":", 1)[1])
        client.server = ("127.0.0.1", port)
        got = []
        for _ in range(300):
            client.send_cue([3.0, 0.0, G], [0.0, 0.0, 0.2])
            time.sleep(0.002)
            got += client.drain()
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    got += client.drain()
    client.close()
    assert proc.returncode == 0, err
    states = [sp.state for sp in got]
    assert "running" in states and "parking" in states and states[-1] == "parked"
    assert states.index("parking") > states.index("running")
    assert max(np.max(np.abs(sp.q - got[-1].q)) for sp in got) > 1e-3  # it moved, then came back
    assert b"parked" in out and b"parking: stop requested" in err


def test_pose_input_sets_the_legs_of_the_pose_and_clamps_an_unreachable_one():
    """--input pose: native SE(3) coordinates (x, y, z, rotation vector) → the leg lengths of that pose
    (computed here by `leg_lengths`), and a pose beyond the stroke stops on the segment, inside the limits."""
    from scipy.spatial.transform import Rotation

    client = CueClient(("127.0.0.1", 9), fmt="json")
    srv = SetpointServer(SG, listen="127.0.0.1:0", send=client.address, input="pose", watchdog=30.0,
                         max_age=30.0)
    srv.start()
    client.server = srv.listen_address
    p_home, _ = srv.mech.home_embedded
    # within one sample of the speed limit and, from rest in one 1 ms sample (2 m/s², 2 rad/s²), of the force limits
    x = np.array([*(p_home + [2e-6, -1e-6, 1e-6]), 2e-6, -1e-6, 1e-6])
    client.send_pose(x)
    client.send_cue([0.0, 0.0, G], [0.0, 0.0, 0.0])  # a cue to a pose server: dropped as wrong_kind
    far = np.array([*(p_home + [0.0, 0.0, 2.0]), 0.0, 0.0, 0.0])
    seq_far = client.send_pose(far)
    answers = {}
    end = time.monotonic() + 30.0
    while len(answers) < 2 and time.monotonic() < end:
        sp = client.recv_setpoint(timeout=1.0)
        if sp is not None and sp.in_seq in (1, seq_far) and sp.state == "running":
            answers.setdefault(sp.in_seq, sp)
    st = srv.stop()
    client.close()
    R = Rotation.from_rotvec(x[3:]).as_matrix()
    assert np.allclose(answers[1].q, pr.leg_lengths(SG, x[:3], R), atol=1e-12)
    assert st["counters"]["dropped"]["wrong_kind"] == 1 and st["counters"]["clamped"] >= 1
    q_far = answers[seq_far].q
    assert np.all(q_far <= SG.l_max + 1e-12) and np.all(np.abs(q_far - answers[1].q) <= SG.max_speed * srv.period
                                                             * (1 + 1e-9))


def test_the_command_exits_2_on_bad_options_before_starting_and_0_after_a_bounded_run(capsys):
    from parallel_robots.cli import main

    for argv in (["--rate", "0"], ["--listen", "192.0.2.1:5"], ["--listen", "127.0.0.1:x"], ["--watchdog", "nan"],
                 ["--send", "127.0.0.1:0"], ["--status", "70000"],
                 ["--algorithm", "mpc", "--input", "pose"], ["--mpc", str(ROOT / "pyproject.toml")],
                 ["--algorithm", "mpc", "--washout", str(ROOT / "pyproject.toml")]):
        assert main(["serve", *argv]) == 2, argv
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("parallel-robots: error:"), (argv, err)
    assert main(["serve", "--listen", "127.0.0.1:0", "--send", "127.0.0.1:9", "--duration", "0.3", "--quiet",
                 "--json"]) == 0
    cap = capsys.readouterr()
    assert cap.err == ""
    out = json.loads(cap.out)
    assert out["state"] == "parked" and out["counters"]["sent"] > 0 and out["counters"]["received"] == 0
    # the Delta streams too (its compiled cone test, `cueing.stream.DeltaLimits`): three crank angles at home
    delta = ROOT / "examples" / "delta.toml"
    assert main(["serve", str(delta), "--listen", "127.0.0.1:0", "--send", "127.0.0.1:9", "--duration", "0.3",
                 "--quiet", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    home = pr.load_robot(delta).home_crank_angles
    assert out["state"] == "parked" and out["counters"]["sent"] > 0
    assert np.allclose(out["setpoint"]["q"], home, atol=1e-12)


def test_the_mpc_server_emits_the_offline_mpc_through_the_clamp():
    """--algorithm mpc: each cue datagram is one MPC update (discretised at the output period) whose cue pose goes
    through the compiled clamp; the set-points equal the offline MPC run of the same cues through `clamp_poses`."""
    from parallel_robots.cueing.clamp import clamp_poses
    from parallel_robots.cueing.mpc import MPCWashout

    T = 120
    t = np.arange(T) * 1e-3
    F = np.column_stack([2.0 * np.sin(2 * np.pi * 2 * t), np.zeros(T), np.full(T, G)])
    W = np.column_stack([np.zeros(T), 0.2 * np.sin(2 * np.pi * 3 * t), np.zeros(T)])
    client = CueClient(("127.0.0.1", 9), fmt="binary")
    srv = SetpointServer(SG, listen="127.0.0.1:0", send=client.address, algorithm="mpc", watchdog=30.0,
                         max_age=30.0)
    with pytest.raises(ServerError, match="MPC washout cues cue datagrams"):
        SetpointServer(SG, listen="127.0.0.1:0", send=client.address, input="pose", algorithm="mpc")
    srv.start()
    client.server = srv.listen_address
    answers = {}
    for k in range(T):
        seq = client.send_cue(F[k], W[k])
        end = time.monotonic() + 30.0
        while seq not in answers and time.monotonic() < end:  # one cue at a time: none is stale
            sp = client.recv_setpoint(timeout=1.0)
            if sp is not None and sp.state == "running":
                answers.setdefault(sp.in_seq, sp)
    st = srv.stop()
    client.close()
    assert st["algorithm"] == "mpc" and st["counters"]["accepted"] == T
    assert sum(st["counters"]["qp"].values()) == T and st["counters"]["qp"]["solved"] >= T - 2
    off = MPCWashout(SG, None, srv.period).run(F, W)
    cl = clamp_poses(SG, off.translation, off.attitude, srv.period)
    got = np.array([answers[k + 1].q for k in range(T)])
    assert np.max(np.abs(got - cl.q)) < 1e-9
    assert np.max(np.abs(cl.q - pr.leg_lengths(SG, *srv.mech.home_embedded))) > 1e-4  # the platform did move


def test_the_server_counts_the_set_points_whose_efforts_exceed_the_limits():
    """A pose request that makes the platform move fast, then a stop: with ±900 N actuators some stop cannot be
    made within the efforts on any pose of its segment; the server counts those set-points (``exceeded``), as
    many as the stream flags on the same requests."""
    import dataclasses

    from parallel_robots.cueing.stream import CueStream

    weak = dataclasses.replace(SG, actuators=dataclasses.replace(SG.actuators, force=(-900.0, 900.0)))
    client = CueClient(("127.0.0.1", 9), fmt="binary")
    srv = SetpointServer(weak, listen="127.0.0.1:0", send=client.address, input="pose", watchdog=30.0,
                         max_age=30.0)
    srv.open()
    p0, _ = srv.mech.home_embedded
    ref = CueStream(weak, None, srv.period)
    flagged = 0
    t = time.time()
    for k in range(60):  # up at the speed limit for 30 samples, then asked to stay (a stop at speed)
        z = p0[2] + SG.max_speed[0] * srv.period * min(k + 1, 30)
        x = np.array([p0[0], p0[1], z, 0.0, 0.0, 0.0])
        srv._accept(encode_input("pose", k + 1, t + 1e-4 * k, x), time.perf_counter())
        ref.step_pose(x[:3], np.eye(3))
        flagged += bool(ref.state.exceeded[0] > 0.0)
    c = srv.status()["counters"]
    srv.close()
    client.close()
    assert c["accepted"] == 60 and flagged >= 1
    assert c["exceeded"] == flagged
