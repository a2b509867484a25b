#!/usr/bin/env python3
"""Robot-side KUKA RSI simulator (stdlib only), written independently of the Rust crate.

Every cycle it sends
    <Rob Type="KUKA"><RIst .../><RSol .../><AIPos A1..A6/><ASPos A1..A6/><Delay D=".."/><IPOC>n</IPOC></Rob>
to the PC over UDP on a loopback address, waits for the reply
    <Sen Type="ImFree"><AK A1..A6/><IPOC>n</IPOC></Sen>
until the next cycle is due, and counts a cycle as late when no reply carrying that
packet's IPOC reached its socket before then, by the kernel's receive timestamp (replies
with another IPOC, or later, are counted as stale and ignored). Should this process itself be
descheduled past a send time by more than a tenth of a cycle, it re-anchors its schedule and
counts a clock overrun instead of sending the missed cycles back to back. Accepted corrections are absolute offsets from the start pose in degrees; the
simulated axes follow them ideally, so the next AIPos is start + correction. It stops after
--cycles cycles or once --late-limit cycles were late, and prints one JSON object.

    python3 tests/rsi_sim.py --pc 127.0.0.1:49152 --cycles 1000
"""

import argparse
import ipaddress
import json
import select
import socket
import struct
import sys
import time
import xml.etree.ElementTree as ET

AXES = ("A1", "A2", "A3", "A4", "A5", "A6")


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--pc", required=True, help="HOST:PORT of the PC side (loopback only)")
    p.add_argument("--cycles", type=int, default=1000)
    p.add_argument("--cycle-ms", type=float, default=4.0)
    p.add_argument("--start", default="0,-90,90,0,45,0", help="six degrees, comma-separated")
    p.add_argument("--correction", default="AK", help="correction element name")
    p.add_argument("--late-limit", type=int, default=100)
    p.add_argument("--ipoc-start", type=int, default=5000)
    p.add_argument("--range-deg", type=float, default=90.0, help="controller correction range")
    p.add_argument("--stall-after", type=int, default=-1,
                   help="fault injection: after sending this cycle, sleep --stall-ms")
    p.add_argument("--stall-ms", type=float, default=0.0)
    return p.parse_args(argv)


def packet(q_deg, commanded_deg, delay, ipoc):
    def axes(tag, q):
        return "<%s %s/>" % (tag, " ".join('%s="%.6f"' % (a, v) for a, v in zip(AXES, q)))

    cart = 'X="0.0" Y="0.0" Z="0.0" A="0.0" B="0.0" C="0.0"'
    return (
        '<Rob Type="KUKA"><RIst %s/><RSol %s/>%s%s<Delay D="%d"/><IPOC>%d</IPOC></Rob>'
        % (cart, cart, axes("AIPos", q_deg), axes("ASPos", commanded_deg), delay, ipoc)
    ).encode("ascii")


def parse_reply(data, correction):
    """(ipoc, [six corrections]) or None when the reply is not a valid <Sen>."""
    try:
        root = ET.fromstring(data)
    except ET.ParseError:
        return None
    if root.tag != "Sen":
        return None
    el = root.find(correction)
    ipoc = root.find("IPOC")
    if el is None or ipoc is None or ipoc.text is None:
        return None
    try:
        values = [float(el.attrib[a]) for a in AXES]
        return int(ipoc.text.strip()), values
    except (KeyError, ValueError):
        return None


def main(argv):
    args = parse_args(argv)
    host, _, port = args.pc.rpartition(":")
    if not ipaddress.ip_address(host).is_loopback:
        print("rsi_sim.py: only loopback addresses are allowed", file=sys.stderr)
        return 2
    pc = (host, int(port))
    start = [float(v) for v in args.start.split(",")]
    if len(start) != 6:
        print("rsi_sim.py: --start needs six values", file=sys.stderr)
        return 2
    cycle = args.cycle_ms / 1000.0
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.setblocking(False)
    # kernel receive timestamps: a reply is judged by when it reached this socket, not by
    # when this (possibly descheduled) process read it
    so_timestampns = getattr(socket, "SO_TIMESTAMPNS", 35)  # 35 on Linux
    sock.setsockopt(socket.SOL_SOCKET, so_timestampns, 1)
    ts_space = socket.CMSG_SPACE(struct.calcsize("qq"))

    def receive():
        data, ancillary, _flags, _addr = sock.recvmsg(4096, ts_space)
        for level, kind, payload in ancillary:
            if level == socket.SOL_SOCKET and kind == so_timestampns:
                sec, nsec = struct.unpack("qq", payload[: struct.calcsize("qq")])
                return data, sec + nsec * 1e-9
        return data, time.time()

    def wall_time_of(t_perf):
        return time.time() - (time.perf_counter() - t_perf)

    correction = [0.0] * 6
    q = list(start)
    stats = {
        "cycles": 0,
        "late_replies": 0,
        "stale_replies": 0,
        "malformed_replies": 0,
        "range_violations": 0,
        "max_step_deg": [0.0] * 6,
        "max_send_lag_us": 0,
        "clock_overruns": 0,
        "stopped_by_late_limit": False,
    }
    # The schedule: cycle k is due at t0 + (k - k0) * cycle. A real controller never falls
    # behind; this process can be descheduled. When its own send is more than a tenth of a
    # cycle late it re-anchors the schedule (a "clock overrun") instead of sending the missed
    # cycles back to back, so the PC always gets (almost) a full cycle to answer.
    t0 = time.perf_counter()
    k0 = 0
    for k in range(args.cycles):
        send_at = t0 + (k - k0) * cycle
        now = time.perf_counter()
        if send_at > now:
            time.sleep(send_at - now)
        woke = time.perf_counter()
        lag = woke - send_at
        stats["max_send_lag_us"] = max(stats["max_send_lag_us"], int(lag * 1e6))
        if lag > 0.1 * cycle and k > 0:
            stats["clock_overruns"] += 1
            t0, k0, send_at = woke, k, woke
        next_at = send_at + cycle
        ipoc = args.ipoc_start + k * int(round(args.cycle_ms))
        commanded = [s + c for s, c in zip(start, correction)]
        try:
            sock.sendto(packet(q, commanded, stats["late_replies"], ipoc), pc)
        except ConnectionRefusedError:
            pass
        stats["cycles"] += 1
        if k == args.stall_after:
            time.sleep(args.stall_ms / 1000.0)
        answer = None
        while True:
            # past the deadline, still read what is already queued: after a stall of this
            # process the reply may have reached the socket before the deadline (its kernel
            # timestamp decides)
            remaining = max(0.0, next_at - time.perf_counter())
            readable, _, _ = select.select([sock], [], [], remaining)
            if not readable:
                break
            try:
                data, arrived = receive()
            except (BlockingIOError, ConnectionRefusedError):
                continue
            reply = parse_reply(data, args.correction)
            if reply is None:
                stats["malformed_replies"] += 1
            elif reply[0] == ipoc and answer is None and arrived <= wall_time_of(next_at):
                answer = reply[1]
            else:
                stats["stale_replies"] += 1
        if answer is None:
            stats["late_replies"] += 1
            if stats["late_replies"] >= args.late_limit:
                stats["stopped_by_late_limit"] = True
                break
            continue
        for i, v in enumerate(answer):
            if abs(v) > args.range_deg:
                stats["range_violations"] += 1
                v = max(-args.range_deg, min(args.range_deg, v))
            stats["max_step_deg"][i] = max(stats["max_step_deg"][i], abs(v - correction[i]))
            correction[i] = v
        q = [s + c for s, c in zip(start, correction)]
    stats["final_q_deg"] = q
    stats["final_correction_deg"] = correction
    print(json.dumps(stats))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
