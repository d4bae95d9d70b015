"""Real-time set-point server (issue 19): latency, output jitter, and the compiled step per sample.

Run: ``python benchmarks/server.py [--seconds S] [--repeats N] [--samples T]``.  It prints

* **the compiled step** (`cueing.stream.CueStream`: washout + IK + feasibility clamp, one compiled call per
  sample) as µs per sample, in its compiled loop (`run_stream`) and called once per sample from Python (the
  server's path), on the example drive telemetry repeated to T samples at 100 Hz on the default hexapod, and
  on a clamp-heavy request (aggressive gains); against the baseline measured in the same run: the offline
  batch pipeline (`ClassicalWashout.run` + `clamp_poses`) per sample on the same telemetry.  The stream's
  poses are first checked against the offline pipeline's (max |Δq| ≤ 1e-9) — a failed check exits 1.
  Issue target: ≤ 5 µs per sample (compiled);
* **the server on loopback**: ``parallel-robots serve`` in a subprocess, a client in this process sending
  cue datagrams at 1 kHz for S seconds (the issue's 10 s by default) and receiving the set-points.  Latency
  datagram in → set-point out is measured by the client (``perf_counter`` before ``sendto`` to the arrival of
  the set-point that answers that sequence number: two socket hops and the server's step) and by the server
  (from its ``recvfrom`` to after its ``sendto``, from the status endpoint), p50 and p99, and the server's CPU
  time per input (process time over the run; the rest of the wall-clock latency is waiting for a core).
  The output period is measured on the client's arrivals while the server runs on its own clock (no input:
  parked, 2 s), and its jitter reported as p99 − p50.  Also: set-points lost or out of order over the S
  seconds (the issue's check: none).  Issue targets: p50 ≤ 100 µs, p99 ≤ 500 µs at 1 kHz.  Baseline, before
  and after the server run: a bare UDP echo process answering the same client loop (`echo_run`), the floor
  of two loopback hops and two process wake-ups on this machine; the ratio server / echo is what the server
  adds;
* **the server with a native client**: the same 1 kHz cues sent and timed by a small C client
  (benchmarks/_udp_client.c, compiled here with ``cc``; skipped by name without a compiler), because a
  Python client's own ``select``/``recv``/``sendto`` is about half the latency above and hardware hosts run
  native code.  Baselines in the same run: the same client against a native echo (the loopback floor, before
  and after) and against the Python echo.

Targets are reported, not asserted.  Run on an otherwise idle machine (the load average is printed).
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from _timing import median_min  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
G = 9.80665
AGGRESSIVE = {"force_scale": 3.0, "rate_scale": 3.0, "translation_omega": 1.0, "translation_limit": 3.0,
              "rotation_limit_deg": 80.0, "tilt_rate_limit_deg_s": 40.0, "tilt_max_deg": 45.0}


def _case(robot, mech, params, f, w, dt, repeats, name):
    from parallel_robots.cueing import ClassicalWashout, clamp_poses
    from parallel_robots.cueing.stream import CueStream

    T = f.shape[0]
    s = CueStream(robot, params, dt)
    wo = ClassicalWashout(params, dt)
    n_call = min(T, 5000)

    def stream():
        s.reset()
        return s.run(f, w)

    def offline():
        o = wo.run(f, w)
        return clamp_poses(mech, o.translation, o.attitude, dt)

    def per_call():
        s.reset()
        for k in range(n_call):
            s.step_cue(f[k], w[k])

    on, off = stream(), offline()
    err = float(np.max(np.abs(on.q - off.q)))
    if not err <= 1e-9:
        raise SystemExit(f"{name}: the stream and the offline pipeline differ by {err:.3g} in q")
    return {"samples": T, "clamped": int(off.clamped.sum()),
            "stream_us": median_min(stream, repeats)[0] / T * 1e6,
            "per_call_us": median_min(per_call, max(1, repeats // 2))[0] / n_call * 1e6,
            "offline_us": median_min(offline, max(1, repeats // 2))[0] / T * 1e6, "max_dq": err}


def step_costs(samples: int, repeats: int) -> dict:
    """µs per sample of the stream (compiled loop, per-call from Python) and of the offline pipeline."""
    import parallel_robots as pr
    from parallel_robots.cueing import example_telemetry
    from parallel_robots.mechanism import as_mechanism

    tel = example_telemetry("drive")
    reps = -(-samples // tel.t.size)
    f = np.tile(tel.f, (reps, 1))[:samples]
    w = np.tile(tel.w, (reps, 1))[:samples]
    robot = pr.default_hexapod()
    mech = as_mechanism(robot)
    out = {}
    for name, params, T in (("default gains", None, samples), ("clamp-heavy (aggressive gains)", AGGRESSIVE, 2000)):
        out[name] = _case(robot, mech, params, f[:T], w[:T], tel.dt, repeats, name)
    return out


def _readline(stream, timeout):
    from parallel_robots.cueing.client import read_line

    return read_line(stream, timeout)


def _client_loop(sock, seconds: float, send, receive) -> None:
    """The 1 kHz client of both measurements: ``send(t)`` every millisecond for ``seconds``, and between sends
    a ``select`` wait (no busy loop: the server needs the core) handing each arriving datagram to
    ``receive(data, arrival perf_counter time)``."""
    import select

    sock.setblocking(False)
    t0 = time.perf_counter()
    nxt = t0
    while (now := time.perf_counter()) - t0 < seconds:
        if now >= nxt:
            nxt += 1e-3
            send(now - t0)
        if select.select([sock], [], [], max(0.0, nxt - time.perf_counter()))[0]:
            while True:
                try:
                    data = sock.recv(1 << 16)
                except BlockingIOError:
                    break
                receive(data, time.perf_counter())
    sock.setblocking(True)


def _start_server(send_port: int, seconds: float):
    """``parallel-robots serve`` in a subprocess sending to 127.0.0.1:send_port → (process, input port, status
    port), once it says it is listening."""
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src") + os.pathsep + os.environ.get("PYTHONPATH", "")}
    proc = subprocess.Popen([sys.executable, "-m", "parallel_robots.cli", "serve", "--listen", "127.0.0.1:0",
                             "--send", f"127.0.0.1:{send_port}", "--status", "0", "--watchdog", "60",
                             "--max-age", "30", "--duration", str(seconds + 120)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env=env)
    line = ""
    while "listening on" not in line and proc.poll() is None:
        line = _readline(proc.stderr, 300.0)
    if "listening on" not in line:
        proc.kill()
        raise SystemExit(f"serve did not start: {proc.communicate()[1][-2000:]}")
    port = int(line.split("listening on ")[1].split()[0].rsplit(":", 1)[1])
    sport = int(line.split("status on ")[1].split()[0].rsplit(":", 1)[1])
    return proc, port, sport


def _stop(proc) -> None:
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.communicate(timeout=120)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def native_client(workdir: Path):
    """Compile benchmarks/_udp_client.c with the C compiler ($CC, else cc) into ``workdir`` → its path, or
    (None, why) when there is no compiler or it fails (the native measurements are then skipped, by name)."""
    import shutil

    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if not cc:
        return None, "no C compiler (cc or $CC) on PATH"
    exe = workdir / "udp_client"
    r = subprocess.run([cc, "-O2", "-o", str(exe), str(ROOT / "benchmarks" / "_udp_client.c"), "-lm"],
                       capture_output=True, text=True)
    if r.returncode != 0:
        return None, f"{cc} failed: {r.stderr.strip()[-300:]}"
    return exe, ""


def native_run(exe: Path, mode: str, seconds: float) -> dict:
    """The native 1 kHz client (`_udp_client.c`) against ``mode``: "server" (``parallel-robots serve``),
    "python-echo" (the `ECHO` process: Python ``recv`` then ``sendto``) or "native-echo" (the same binary's
    ``reflect`` mode: the loopback floor of two hops and two wake-ups).  Latency p50/p99 (µs) of the answers it
    matched, and how many it sent."""
    import socket

    cl = subprocess.Popen([str(exe), "server" if mode == "server" else "echo", str(seconds)], stdin=subprocess.PIPE,
                          stdout=subprocess.PIPE, text=True)
    other = None
    try:
        cport = int(cl.stdout.readline())
        if mode == "server":
            other, port, _ = _start_server(cport, seconds)
        elif mode == "python-echo":
            other = subprocess.Popen([sys.executable, "-c", ECHO, str(cport)], stdout=subprocess.PIPE, text=True)
            port = int(other.stdout.readline())
        else:
            other = subprocess.Popen([str(exe), "reflect"], stdout=subprocess.PIPE, text=True)
            port = int(other.stdout.readline())
        cl.stdin.write(f"{port}\n")
        cl.stdin.flush()
        out = cl.stdout.readline().split()
        cl.wait(timeout=seconds + 60)
        if mode != "server":
            s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            s.sendto(b"stop", ("127.0.0.1", port))
            s.close()
            other.wait(timeout=30)
    finally:
        if other is not None:
            _stop(other)
        if cl.poll() is None:
            cl.kill()
            cl.wait()
    lat = np.array(out[1:], dtype=float)
    return {"sent": int(out[0]), "n": int(lat.size), "p50": float(np.percentile(lat, 50)) if lat.size else math.nan,
            "p99": float(np.percentile(lat, 99)) if lat.size else math.nan}


def server_run(seconds: float) -> dict:
    """Latency, losses and the output period of ``parallel-robots serve`` on loopback with a 1 kHz client."""

    from parallel_robots.cueing.client import CueClient, query_status
    from parallel_robots.cueing.server import decode_setpoint

    client = CueClient(("127.0.0.1", 9))
    proc, port, sport = _start_server(client.address[1], seconds)
    try:
        client.server = ("127.0.0.1", port)
        # 1. the output on the server's own clock (parked, no input): inter-arrival times at the client
        arr = []
        end = time.perf_counter() + 2.0
        while time.perf_counter() < end:
            sp = client.recv_setpoint(timeout=0.1)
            if sp is not None:
                arr.append(time.perf_counter())
        periods = np.diff(arr) * 1e6
        # 2. a 1 kHz client for `seconds`
        st0 = query_status(("127.0.0.1", sport))
        sent_at = {}
        got = []
        lat = []
        def send(tt):
            seq = client.seq + 1
            sent_at[seq] = time.perf_counter()
            client.send_cue([2.0 * np.sin(3.0 * tt), np.sin(2.0 * tt), G], [0.0, 0.0, 0.3 * np.sin(tt)])

        def receive(data, t_arr):
            sp = decode_setpoint(data)
            got.append(sp)
            if sp.in_seq in sent_at and sp.state == "running":
                lat.append(t_arr - sent_at.pop(sp.in_seq))

        _client_loop(client.sock, seconds, send, receive)
        time.sleep(0.2)
        for sp in client.drain():
            got.append(sp)
        st = query_status(("127.0.0.1", sport))
        proc.terminate()
        proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    client.close()
    seqs = np.array([sp.seq for sp in got])
    answered = {sp.in_seq for sp in got}
    sent = client.seq
    lat = np.array(lat) * 1e6
    return {"sent": sent, "accepted": st["counters"]["accepted"], "dropped": sum(st["counters"]["dropped"].values()),
            "setpoints": len(got), "lost": int(seqs[-1] - seqs[0] + 1 - len(seqs)) if len(seqs) else None,
            "out_of_order": int(np.sum(np.diff(seqs) <= 0)), "unanswered": int(sum(1 for k in range(1, sent + 1)
                                                                                     if k not in answered)),
            "client_p50": float(np.percentile(lat, 50)), "client_p99": float(np.percentile(lat, 99)),
            "server_p50": st["latency_us"]["p50"], "server_p99": st["latency_us"]["p99"],
            "cpu_per_input": (st["cpu_s"] - st0["cpu_s"]) / max(1, st["counters"]["accepted"]) * 1e6,
            "period_p50": float(np.percentile(periods, 50)), "period_p99": float(np.percentile(periods, 99)),
            "exit": proc.returncode}


ECHO = """
import socket, sys
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
s.bind(("127.0.0.1", 0))
print(s.getsockname()[1], flush=True)
dest = ("127.0.0.1", int(sys.argv[1]))
while True:
    data = s.recv(65536)
    if data == b"stop":
        break
    s.sendto(data, dest)
"""


def echo_run(seconds: float) -> dict:
    """The floor of the loopback latency on this machine, measured the way `server_run` measures the server:
    a bare UDP echo (a Python process: ``recv`` then ``sendto``, no work) answering the same 1 kHz client loop
    (the same ``select`` wait).  The server's latency over this is what the server itself costs."""
    import socket
    import struct

    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    proc = subprocess.Popen([sys.executable, "-c", ECHO, str(sock.getsockname()[1])], stdout=subprocess.PIPE,
                            text=True)
    try:
        dest = ("127.0.0.1", int(proc.stdout.readline()))
        sent_at, lat = {}, []

        def send(tt):
            seq = len(sent_at) + len(lat) + 1
            sent_at[seq] = time.perf_counter()
            sock.sendto(struct.pack("<q", seq) + bytes(56), dest)  # a cue datagram's size

        def receive(data, t_arr):
            k = struct.unpack("<q", data[:8])[0]
            if k in sent_at:
                lat.append(t_arr - sent_at.pop(k))

        _client_loop(sock, seconds, send, receive)
        sock.sendto(b"stop", dest)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        sock.close()
    lat = np.array(lat) * 1e6
    return {"n": int(lat.size), "p50": float(np.percentile(lat, 50)), "p99": float(np.percentile(lat, 99))}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=10.0, help="length of the 1 kHz client run (s)")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--samples", type=int, default=20000)
    a = ap.parse_args(argv)
    costs = step_costs(a.samples, a.repeats)
    print(f"set-point server benchmark; load average {os.getloadavg()[0]:.2f}")
    print("compiled step (washout + IK + clamp), default hexapod, drive telemetry at 100 Hz:")
    for name, c in costs.items():
        print(f"  {name}: {c['samples']} samples, {c['clamped']} clamped (stream = offline to {c['max_dq']:.1e})")
        print(f"    stream, compiled loop        {c['stream_us']:9.3f} µs/sample   target ≤ 5: "
              f"{'met' if c['stream_us'] <= 5 else 'MISSED'}")
        print(f"    stream, one call per sample  {c['per_call_us']:9.3f} µs/sample (the server's path)")
        print(f"    baseline: offline pipeline   {c['offline_us']:9.3f} µs/sample   ratio baseline / stream "
              f"{c['offline_us'] / c['stream_us']:7.1f}×")
    echo0 = echo_run(min(a.seconds, 5.0))
    r = server_run(a.seconds)
    echo1 = echo_run(min(a.seconds, 5.0))
    print(f"server on loopback, 1 kHz client for {a.seconds:g} s: {r['sent']} cues sent, {r['accepted']} accepted, "
          f"{r['dropped']} dropped; {r['setpoints']} set-points received, {r['lost']} lost, {r['out_of_order']} out "
          f"of order, {r['unanswered']} cues without their set-point; serve exit status {r['exit']}")
    ok = r["client_p50"] <= 100 and r["client_p99"] <= 500
    print(f"  latency datagram in -> set-point out (client, 2 hops): p50 {r['client_p50']:7.1f} µs, p99 "
          f"{r['client_p99']:7.1f} µs   targets 100 / 500: {'met' if ok else 'MISSED'}")
    e50 = 0.5 * (echo0["p50"] + echo1["p50"])
    e99 = 0.5 * (echo0["p99"] + echo1["p99"])
    print(f"  baseline: a bare UDP echo process, same client loop:  p50 {e50:7.1f} µs, p99 {e99:7.1f} µs "
          f"(before {echo0['p50']:.1f} / after {echo1['p50']:.1f} µs p50); ratio server / echo p50 "
          f"{r['client_p50'] / e50:5.2f}×, p99 {r['client_p99'] / e99:5.2f}×")
    print(f"  latency inside the server (recvfrom -> sendto):       p50 {r['server_p50']:7.1f} µs, p99 "
          f"{r['server_p99']:7.1f} µs")
    print(f"  server CPU time per input (process time over the run / inputs; includes the ticks): "
          f"{r['cpu_per_input']:7.1f} µs")
    print(f"  output period at the client (server's clock, 1 kHz):  p50 {r['period_p50']:7.1f} µs, jitter p99 - p50 "
          f"{r['period_p99'] - r['period_p50']:7.1f} µs")
    with tempfile.TemporaryDirectory() as tmp:
        exe, why = native_client(Path(tmp))
        if exe is None:
            print(f"native client: skipped ({why})")
            return
        floor0 = native_run(exe, "native-echo", min(a.seconds, 5.0))
        pecho = native_run(exe, "python-echo", min(a.seconds, 5.0))
        nat = native_run(exe, "server", a.seconds)
        floor1 = native_run(exe, "native-echo", min(a.seconds, 5.0))
    ok = nat["p50"] <= 100 and nat["p99"] <= 500
    print("native client (benchmarks/_udp_client.c, the same 1 kHz cues; a hardware host's client is native code):")
    print(f"  latency datagram in -> set-point out (native client): p50 {nat['p50']:7.1f} µs, p99 {nat['p99']:7.1f} µs"
          f"   targets 100 / 500: {'met' if ok else 'MISSED'}  ({nat['n']} of {nat['sent']} cues answered)")
    f50 = 0.5 * (floor0["p50"] + floor1["p50"])
    f99 = 0.5 * (floor0["p99"] + floor1["p99"])
    print(f"  baseline: native echo (the loopback floor):           p50 {f50:7.1f} µs, p99 {f99:7.1f} µs "
          f"(before {floor0['p50']:.1f} / after {floor1['p50']:.1f} µs p50); ratio server / floor p50 "
          f"{nat['p50'] / f50:5.2f}×")
    print(f"  baseline: Python echo (recv + sendto in Python):      p50 {pecho['p50']:7.1f} µs, p99 "
          f"{pecho['p99']:7.1f} µs; ratio server / Python echo p50 {nat['p50'] / pecho['p50']:5.2f}×")


if __name__ == "__main__":
    main()
