#!/usr/bin/env python3
"""The RSI side of tests/ros/bridge_peer.py (stdlib only; loopback only): a robot that the
kuka_bridge node streams to, and a foreign sender that it must ignore. Each runs as its own
process, so that the DDS peer's Python does not delay its cycle, and is driven over
stdin/stdout, one line each:

    report       -> one JSON line: the stats so far
    phase NAME   -> start a new phase: its maxima are kept apart from the earlier ones
    quit         -> one JSON line, then exit (also on end of stdin)

robot (`--role robot`): sends `<Rob>` (frame layout of tests/rsi_sim.py: AIPos, ASPos,
Delay D = late count, IPOC) to `--pc` every `--cycle-ms` from 127.0.0.1, and applies a
reply's `<AK>` (absolute correction from the start pose, in degrees) only when the reply
carries that cycle's IPOC and reached its socket (kernel receive timestamp) before the next
cycle was due; otherwise the cycle is late, the correction held, and the next frame's Delay
count says so (as a KUKA controller does; the bridge then rolls back). Over the applied
corrections it records, per axis, the largest step per cycle and the largest change of step
between two applied cycles (the controller's velocity and acceleration, in ° per cycle and
° per cycle²), globally and per phase.

foreign (`--role foreign`): sends well-formed `<Rob>` frames to `--pc` every `--cycle-ms`
from `--bind` (127.0.0.2) and counts every datagram that comes back (there must be none).
"""

import argparse
import ipaddress
import json
import os
import select
import socket
import struct
import sys
import time
import xml.etree.ElementTree as ET

AXES = ("A1", "A2", "A3", "A4", "A5", "A6")


def packet(q_deg, commanded_deg, delay, ipoc):
    def axes(tag, q):
        return "<%s %s/>" % (tag, " ".join('%s="%.6f"' % (a, v) for a, v in zip(AXES, q)))

    cart = 'X="0.0" Y="0.0" Z="0.0" A="0.0" B="0.0" C="0.0"'
    return (
        '<Rob Type="KUKA"><RIst %s/><RSol %s/>%s%s<Delay D="%d"/><IPOC>%d</IPOC></Rob>'
        % (cart, cart, axes("AIPos", q_deg), axes("ASPos", commanded_deg), delay, ipoc)
    ).encode("ascii")


def parse_reply(data):
    """(ipoc, [six corrections]) or None when the reply is not a valid <Sen> with <AK>."""
    try:
        root = ET.fromstring(data)
    except ET.ParseError:
        return None
    if root.tag != "Sen":
        return None
    el = root.find("AK")
    ipoc = root.find("IPOC")
    if el is None or ipoc is None or ipoc.text is None:
        return None
    try:
        return int(ipoc.text.strip()), [float(el.attrib[a]) for a in AXES]
    except (KeyError, ValueError):
        return None


class Control:
    """Line commands on stdin, without blocking the cycle."""

    def __init__(self):
        self.buf = b""
        self.eof = False

    def commands(self):
        out = []
        while not self.eof and select.select([0], [], [], 0)[0]:
            chunk = os.read(0, 4096)
            if not chunk:
                self.eof = True
                out.append("quit")
                break
            self.buf += chunk
        while b"\n" in self.buf:
            line, self.buf = self.buf.split(b"\n", 1)
            if line.strip():
                out.append(line.decode().strip())
        return out


def emit(obj):
    sys.stdout.write(json.dumps(obj) + "\n")
    sys.stdout.flush()


WINDOW = 5  # cycles: the windowed step and change of step average the reply's rounding away


def new_maxima():
    return {"cycles": 0, "applied": 0, "late": 0, "max_step_deg": [0.0] * 6, "max_dstep_deg": [0.0] * 6,
            "window": WINDOW, "max_step_windowed_deg": [0.0] * 6, "max_dstep_windowed_deg": [0.0] * 6,
            "last_step_deg": [0.0] * 6}


def robot(args, pc):
    start = [float(v) for v in args.start.split(",")]
    cycle = args.cycle_ms / 1000.0
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.setblocking(False)
    so_timestampns = getattr(socket, "SO_TIMESTAMPNS", 35)
    sock.setsockopt(socket.SOL_SOCKET, so_timestampns, 1)
    ts_space = socket.CMSG_SPACE(struct.calcsize("qq"))

    def receive():
        data, ancillary, _flags, addr = sock.recvmsg(4096, ts_space)
        for level, kind, payload in ancillary:
            if level == socket.SOL_SOCKET and kind == so_timestampns:
                sec, nsec = struct.unpack("qq", payload[: struct.calcsize("qq")])
                return data, sec + nsec * 1e-9, addr
        return data, time.time(), addr

    def wall_time_of(t_perf):
        return time.time() - (time.perf_counter() - t_perf)

    correction = [0.0] * 6
    step = [0.0] * 6  # of the last applied cycle
    have_step = False
    history = [list(correction)]  # the last 2 * WINDOW + 1 applied corrections
    total = {"cycles": 0, "late": 0, "stale": 0, "malformed": 0, "clock_overruns": 0, "max_send_lag_us": 0,
             "from_others": 0, "range_violations": 0}
    glob = new_maxima()
    phases = {}
    phase_name, phase = "start", new_maxima()
    ctl = Control()

    def report():
        return {"role": "robot", "address": "%s:%d" % sock.getsockname(), **total, "global": glob,
                "phases": {**phases, phase_name: phase}, "phase": phase_name,
                "q_deg": [s + c for s, c in zip(start, correction)], "correction_deg": correction}

    t0 = time.perf_counter()
    k0 = 0
    k = 0
    while True:
        for cmd in ctl.commands():
            if cmd == "report":
                emit(report())
            elif cmd.startswith("phase "):
                phases[phase_name] = phase
                phase_name, phase = cmd.split(" ", 1)[1], new_maxima()
                emit({"phase": phase_name})
            elif cmd == "quit":
                emit(report())
                return 0
        send_at = t0 + (k - k0) * cycle
        now = time.perf_counter()
        if send_at > now:
            time.sleep(send_at - now)
        woke = time.perf_counter()
        lag = woke - send_at
        total["max_send_lag_us"] = max(total["max_send_lag_us"], int(lag * 1e6))
        if lag > 0.1 * cycle and k > 0:
            # descheduled: re-anchor rather than send the missed cycles back to back
            total["clock_overruns"] += 1
            t0, k0, send_at = woke, k, woke
        next_at = send_at + cycle
        ipoc = args.ipoc_start + k * int(round(args.cycle_ms))
        q = [s + c for s, c in zip(start, correction)]
        try:
            sock.sendto(packet(q, q, total["late"], ipoc), pc)
        except ConnectionRefusedError:
            pass
        k += 1
        total["cycles"] += 1
        for m in (glob, phase):
            m["cycles"] += 1
        answer = None
        while True:
            remaining = max(0.0, next_at - time.perf_counter())
            readable, _, _ = select.select([sock], [], [], remaining)
            if not readable:
                break
            try:
                data, arrived, addr = receive()
            except (BlockingIOError, ConnectionRefusedError):
                continue
            if addr != pc:
                total["from_others"] += 1
                continue
            reply = parse_reply(data)
            if reply is None:
                total["malformed"] += 1
            elif reply[0] == ipoc and answer is None and arrived <= wall_time_of(next_at):
                answer = reply[1]
            else:
                total["stale"] += 1
        if answer is None:
            total["late"] += 1
            for m in (glob, phase):
                m["late"] += 1
            continue
        new_step = []
        for i, v in enumerate(answer):
            if abs(v) > args.range_deg:
                total["range_violations"] += 1
                v = max(-args.range_deg, min(args.range_deg, v))
            new_step.append(v - correction[i])
            correction[i] = v
        history.append(list(correction))
        del history[:-(2 * WINDOW + 1)]
        for m in (glob, phase):
            m["applied"] += 1
            m["last_step_deg"] = new_step
            for i in range(6):
                m["max_step_deg"][i] = max(m["max_step_deg"][i], abs(new_step[i]))
                if have_step:
                    m["max_dstep_deg"][i] = max(m["max_dstep_deg"][i], abs(new_step[i] - step[i]))
                # over WINDOW cycles: mean step, and mean change of step (second difference
                # with lag WINDOW / WINDOW²); the rounding of the reply's 4 decimals weighs
                # WINDOW (WINDOW²) times less there
                if len(history) > WINDOW:
                    v = abs(history[-1][i] - history[-1 - WINDOW][i]) / WINDOW
                    m["max_step_windowed_deg"][i] = max(m["max_step_windowed_deg"][i], v)
                if len(history) > 2 * WINDOW:
                    a = abs(history[-1][i] - 2 * history[-1 - WINDOW][i] + history[-1 - 2 * WINDOW][i])
                    m["max_dstep_windowed_deg"][i] = max(m["max_dstep_windowed_deg"][i], a / WINDOW ** 2)
        step, have_step = new_step, True


def foreign(args, pc):
    cycle = args.cycle_ms / 1000.0
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind((args.bind, 0))
    sock.setblocking(False)
    stats = {"role": "foreign", "address": "%s:%d" % sock.getsockname(), "sent": 0, "send_errors": 0,
             "received": 0, "received_from": []}
    ctl = Control()
    q = [float(v) for v in args.start.split(",")]
    t_next = time.perf_counter()
    k = 0
    while True:
        for cmd in ctl.commands():
            if cmd in ("report", "quit"):
                emit(stats)
            if cmd == "quit":
                return 0
        try:
            sock.sendto(packet(q, q, 0, 900000 + 4 * k), pc)
            stats["sent"] += 1
        except OSError:
            stats["send_errors"] += 1
        k += 1
        t_next += cycle
        while True:
            remaining = t_next - time.perf_counter()
            if remaining <= 0:
                t_next = max(t_next, time.perf_counter() - cycle)  # no bursts after a stall
                break
            if select.select([sock], [], [], remaining)[0]:
                try:
                    _data, addr = sock.recvfrom(4096)
                except (BlockingIOError, ConnectionRefusedError):
                    continue
                stats["received"] += 1
                if len(stats["received_from"]) < 10:
                    stats["received_from"].append("%s:%d" % addr)


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--role", choices=("robot", "foreign"), required=True)
    p.add_argument("--pc", required=True, help="HOST:PORT of the bridge (loopback only)")
    p.add_argument("--bind", default="127.0.0.2", help="foreign: the address to send from (loopback)")
    p.add_argument("--cycle-ms", type=float, default=4.0)
    p.add_argument("--start", default="0,-90,90,0,45,0", help="six degrees, comma-separated")
    p.add_argument("--ipoc-start", type=int, default=5000)
    p.add_argument("--range-deg", type=float, default=90.0, help="controller correction range")
    args = p.parse_args(argv)
    host, _, port = args.pc.rpartition(":")
    if not ipaddress.ip_address(host).is_loopback or not ipaddress.ip_address(args.bind).is_loopback:
        print("rsi_peers.py: only loopback addresses are allowed", file=sys.stderr)
        return 2
    pc = (host, int(port))
    return robot(args, pc) if args.role == "robot" else foreign(args, pc)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
