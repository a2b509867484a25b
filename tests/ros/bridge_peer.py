"""Real-peer scenario of the kuka_bridge node: Eclipse Cyclone DDS (PyPI `cyclonedds`) as
the ROS 2 side, tests/ros/rsi_peers.py as the robot (127.0.0.1) and as a foreign RSI
sender (127.0.0.2) running throughout. Run inside a private network namespace (netns.sh).
Writes what it saw to OUT/result.json; tests/ros/tests/bridge_peer.rs checks it.

  python3 bridge_peer.py --bin-dir target/debug --out DIR

1. a hostile trajectory (2 points, 1e7 s apart) is refused naming max_duration_s; the node
   keeps answering the robot and its memory stays small;
2. a trajectory with its joints in reverse order, from the robot's pose, is accepted and
   streamed to the right end pose;
3. a trajectory with an unknown joint name is refused naming it;
4. ~/stop while a long trajectory streams: success, stopping → stopped, every step and
   change of step the robot executed within the speed and acceleration limits;
5. the foreign sender is counted (foreign_packets, last_foreign_sender) and never answered.
"""
import argparse
import json
import math
import os
import signal
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import peer  # noqa: E402
import ros_types as T  # noqa: E402
from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.util import duration  # noqa: E402

ROBOT_JOINTS = [f"joint_{i}" for i in range(1, 7)]
START_DEG = [0.0, -90.0, 90.0, 0.0, 45.0, 0.0]
RSI_ADDRESS = "127.0.0.1:49152"
DIAG_NAME = "/kuka_bridge: RSI"
# trajectory 2: the end offsets (robot order A1..A6), all different so a wrong mapping shows
T2_DELTA_DEG = [4.0, -3.0, 2.0, -5.0, 6.0, -7.0]
T2_DURATION_S = 2.0
# trajectory 4: cruise speeds (°/s, signed), smooth 1 s ramps, 5 s cruise (60° of travel at
# most, inside the ±90° correction range and the joint limits)
T4_SPEED_DEG_S = [10.0, 6.0, -8.0, -10.0, 8.0, -10.0]
T4_RAMP_S, T4_CRUISE_S = 1.0, 5.0
DEEP = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.Durability.Volatile,
           Policy.History.KeepLast(200))


class Child:
    """A rsi_peers.py process driven over stdin/stdout."""

    def __init__(self, args, log_path):
        self.log = open(log_path, "w")
        self.p = subprocess.Popen([sys.executable, os.path.join(HERE, "rsi_peers.py"), *args],
                                  stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self.log, text=True,
                                  bufsize=1)

    def ask(self, line):
        self.p.stdin.write(line + "\n")
        self.p.stdin.flush()
        out = self.p.stdout.readline()
        if not out:
            raise RuntimeError(f"rsi_peers.py ({line}) ended; see its log")
        return json.loads(out)

    def quit(self):
        try:
            r = self.ask("quit")
        except (RuntimeError, BrokenPipeError, ValueError) as e:
            r = {"error": str(e)}
        try:
            self.p.wait(5)
        except subprocess.TimeoutExpired:
            self.p.kill()
        return r


def rss_kb(pid):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return None


def dur(t_s):
    sec = int(math.floor(t_s))
    return T.Duration(sec=sec, nanosec=int(round((t_s - sec) * 1e9)))


def trajectory(names, points_deg, times_s):
    """A JointTrajectory; `points_deg` rows are in `names` order, in degrees."""
    return T.JointTrajectory(
        header=T.Header(frame_id="base_link"), joint_names=list(names),
        points=[T.JointTrajectoryPoint(positions=[math.radians(v) for v in row], time_from_start=dur(t))
                for row, t in zip(points_deg, times_s)])


def t4_offset(t):
    """Distance along trajectory 4 per unit cruise speed at time t (s): 1-cos ramps."""
    r, c = T4_RAMP_S, T4_CRUISE_S
    total = r + c + r

    def ramp(u):  # ∫ (1 - cos(π u / r)) / 2
        return u / 2 - r / (2 * math.pi) * math.sin(math.pi * u / r)

    if t <= r:
        return ramp(t)
    if t <= r + c:
        return ramp(r) + (t - r)
    return ramp(r) + c + (r / 2) - ramp(total - t) if t < total else ramp(r) + c + r / 2


class Watch:
    """Everything the bridge publishes, taken as it comes."""

    def __init__(self, dp):
        self.diag_reader = peer.subscribe(dp, "/diagnostics", T.DiagnosticArray, DEEP)
        self.states_reader = peer.subscribe(dp, "/joint_states", T.JointState, DEEP)
        self.diags = []
        self.states = 0
        self.last_state = None
        self.t0 = time.monotonic()

    def pump(self):
        for arr in self.diag_reader.take(N=200):
            for s in arr.status:
                if s.name == DIAG_NAME:
                    self.diags.append({"t": round(time.monotonic() - self.t0, 3), "level": int(s.level),
                                       "message": s.message, "values": {kv.key: kv.value for kv in s.values}})
        for js in self.states_reader.take(N=200):
            self.states += 1
            self.last_state = {"name": list(js.name), "position": list(js.position)}

    def wait(self, pred, timeout_s, since=0):
        """The first status from index `since` on that satisfies `pred`, or None."""
        deadline = time.monotonic() + timeout_s
        k = since
        while True:
            self.pump()
            while k < len(self.diags):
                if pred(self.diags[k]):
                    return self.diags[k]
                k += 1
            if time.monotonic() > deadline:
                return None
            time.sleep(0.005)

    def states_over(self, seconds):
        n0 = self.states
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.pump()
            time.sleep(0.01)
        return self.states - n0


def wait_matched(pred, timeout_s, what):
    deadline = time.monotonic() + timeout_s
    while not pred():
        if time.monotonic() > deadline:
            raise TimeoutError(f"no match: {what}")
        time.sleep(0.02)


def scenario(args, res, node, robot, foreign_peer):
    dp = peer.participant()
    w = Watch(dp)
    traj_writer = peer.publish(dp, "/planned_trajectory", T.JointTrajectory)
    stop = peer.ServiceClient(dp, "/kuka_bridge/stop", T.TriggerRequest, T.TriggerResponse)
    wait_matched(lambda: len(traj_writer.get_matched_subscriptions()) > 0, 30, "/planned_trajectory")
    wait_matched(lambda: len(stop.writer.get_matched_subscriptions()) > 0
                 and len(stop.reader.get_matched_publications()) > 0, 30, "/kuka_bridge/stop")
    # the robot is answered: holding, joint states flow
    first = w.wait(lambda d: d["values"].get("state") == "holding", 30)
    res["first_holding"] = first
    if first is None:
        raise TimeoutError("the bridge never reported state holding")
    res["joint_states_first_s"] = w.states_over(1.0)

    # 1. hostile: two points 1e7 s apart, valid joints
    rss_before = rss_kb(node.pid)
    robot_before = robot.ask("report")["cycles"]
    k = len(w.diags)
    traj_writer.write(trajectory(ROBOT_JOINTS, [START_DEG, START_DEG], [0.0, 1e7]))
    refused = w.wait(lambda d: d["message"].startswith("planned_trajectory"), 20, k)
    res["hostile"] = {"status": refused, "rss_kb_before": rss_before}
    res["hostile"]["joint_states_after_1s"] = w.states_over(1.0)
    res["hostile"]["rss_kb_after"] = rss_kb(node.pid)
    res["hostile"]["robot_cycles_after_1s"] = robot.ask("report")["cycles"] - robot_before
    res["hostile"]["node_alive"] = node.poll() is None

    # 3. an unknown joint name
    k = len(w.diags)
    names = ROBOT_JOINTS[:5] + ["joint_7"]
    traj_writer.write(trajectory(names, [START_DEG, START_DEG], [0.0, 1.0]))
    res["unknown_joint"] = {"name": "joint_7",
                            "status": w.wait(lambda d: d["message"].startswith("planned_trajectory"), 20, k)}

    # 2. joints in reverse order, from the robot's pose
    end_deg = [s + d for s, d in zip(START_DEG, T2_DELTA_DEG)]
    rev = list(reversed(range(6)))
    k = len(w.diags)
    traj_writer.write(trajectory([ROBOT_JOINTS[i] for i in rev],
                                 [[START_DEG[i] for i in rev], [end_deg[i] for i in rev]], [0.0, T2_DURATION_S]))
    acc = w.wait(lambda d: d["message"].startswith("planned_trajectory"), 20, k)
    done = w.wait(lambda d: d["values"].get("state") == "finished", T2_DURATION_S + 20, k)
    time.sleep(0.2)  # a few held cycles, and joint states of the end pose
    w.pump()
    res["reordered"] = {"status": acc, "finished": done is not None, "expected_end_deg": end_deg,
                        "wrong_mapping_end_deg": [end_deg[rev[i]] for i in range(6)],
                        "robot": robot.ask("report"), "joint_state": w.last_state}

    # 4. a long trajectory from there, stopped while it streams
    total = 2 * T4_RAMP_S + T4_CRUISE_S
    times = [round(0.1 * j, 6) for j in range(int(round(total / 0.1)) + 1)]
    points = [[e + v * t4_offset(t) for e, v in zip(end_deg, T4_SPEED_DEG_S)] for t in times]
    k = len(w.diags)
    traj_writer.write(trajectory(ROBOT_JOINTS, points, times))
    acc4 = w.wait(lambda d: d["message"].startswith("planned_trajectory"), 20, k)
    streaming = w.wait(lambda d: d["values"].get("state") == "streaming", 10, k)
    res["long"] = {"status": acc4, "streaming_seen": streaming is not None, "trajectory_end_deg": points[-1],
                   "duration_s": total}
    if acc4 is None or streaming is None:
        raise RuntimeError(f"the long trajectory did not stream: {acc4}")
    # into the cruise (the ramp is 1 s), then stop
    t_cruise = time.monotonic() + T4_RAMP_S + 0.5
    while time.monotonic() < t_cruise:
        w.pump()
        time.sleep(0.01)
    res["long"]["before_stop"] = robot.ask("report")
    robot.ask("phase stop")
    k = len(w.diags)
    t_call = time.monotonic()
    reply, dt = stop.call(T.TriggerRequest(), timeout_s=20, retry_s=2)
    res["stop"] = {"success": reply.success, "message": reply.message, "reply_s": dt,
                   "called_at_s": round(t_call - w.t0, 3)}
    stopped = w.wait(lambda d: d["values"].get("state") == "stopped", 10, k)
    time.sleep(0.5)
    w.pump()
    res["stop"]["states_after"] = sorted({d["values"].get("state") for d in w.diags[k:]})
    res["stop"]["stopped"] = stopped
    res["stop"]["robot"] = robot.ask("report")
    time.sleep(0.3)
    res["stop"]["robot_later"] = robot.ask("report")

    # 5. the foreign sender, running since before the robot
    w.pump()
    res["last_diag"] = w.diags[-1] if w.diags else None
    res["foreign"] = foreign_peer.ask("report")
    res["joint_states_total"] = w.states
    res["diagnostics"] = w.diags


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin-dir", required=True)
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    if os.environ.get("UV_PRINT_IN_NETNS") != "1":
        sys.exit("bridge_peer.py: run me through tests/ros/netns.sh (DDS must stay in a private namespace)")
    os.makedirs(args.out, exist_ok=True)
    t_start = time.monotonic()
    res = {}
    log = open(os.path.join(args.out, "kuka_bridge.log"), "w")
    node = subprocess.Popen(
        [os.path.join(args.bin_dir, "kuka_bridge"), "--ros-args",
         "-p", f"rsi_address:={RSI_ADDRESS}", "-p", "simulator:=false", "-p", "robot_address:=127.0.0.1",
         "-p", "max_duration_s:=3600.0", "-p", "on_new_trajectory:=refuse", "-p", "publish_rate_hz:=50.0",
         "-p", "service_mapping:=cyclone"],
        stdout=log, stderr=subprocess.STDOUT)
    foreign_peer = robot = None
    try:
        foreign_peer = Child(["--role", "foreign", "--pc", RSI_ADDRESS, "--bind", "127.0.0.2"],
                             os.path.join(args.out, "foreign.log"))
        time.sleep(0.3)  # foreign packets first: they must not become the robot
        robot = Child(["--role", "robot", "--pc", RSI_ADDRESS, "--start", ",".join(map(str, START_DEG))],
                      os.path.join(args.out, "robot.log"))
        scenario(args, res, node, robot, foreign_peer)
    except Exception as e:  # reported in the JSON; the Rust test fails on it
        res["error"] = f"{type(e).__name__}: {e}"
    finally:
        if node.poll() is None:
            node.send_signal(signal.SIGTERM)
        try:
            res["exit_code"] = node.wait(10)
        except subprocess.TimeoutExpired:
            node.kill()
            res["exit_code"] = "did not stop within 10 s of SIGTERM"
        if robot is not None:
            res["robot_final"] = robot.quit()
        if foreign_peer is not None:
            res["foreign_final"] = foreign_peer.quit()
        res["wall_s"] = round(time.monotonic() - t_start, 2)
        with open(os.path.join(args.out, "result.json"), "w") as f:
            json.dump(res, f, indent=1)
    brief = {k: res.get(k) for k in ("error", "exit_code", "wall_s")}
    brief["hostile"] = ((res.get("hostile") or {}).get("status") or {}).get("message")
    brief["stop"] = (res.get("stop") or {}).get("message")
    brief["foreign_received"] = (res.get("foreign_final") or {}).get("received")
    print(json.dumps(brief, indent=1))
    print(f"bridge_peer.py: everything recorded in {os.path.join(args.out, 'result.json')}")


if __name__ == "__main__":
    main()
