"""Real-peer scenario with the stock ROS 2 client stack: rclpy (Kilted, 9.1.2) over
rmw_fastrtps_cpp, the default middleware of ROS 2, from the venv that scripts/ros2_venv.sh
makes. Run inside a private network namespace (netns.sh), with .deps/ros2-venv/env.sh sourced.
Writes what it saw as JSON; the Rust test (tests/ros/tests/stock_peer.rs) checks it.

  python stock_peer.py --bin-dir target/debug --cnc-file PART --out DIR [--service-mapping enhanced]
                       [--bench 20]
"""
import argparse
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import nodes  # noqa: E402

def start_nodes(bin_dir, cnc_file, out, mapping):
    common = ["-p", f"service_mapping:={mapping}"] if mapping else []
    specs = [
        ("cnc_importer", ["-p", f"cnc_file:={cnc_file}"]),
        ("planner", []),
        ("evaluator", []),
    ]
    return nodes.start_nodes(bin_dir, out, specs, common)



class Peer:
    def __init__(self):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        self.rclpy = rclpy
        self.node = rclpy.create_node("uv_print_stock_peer")
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)

    def spin_until(self, cond, timeout_s):
        end = time.monotonic() + timeout_s
        while not cond() and time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.005)
        return cond()

    def take_one(self, msg_type, topic, qos, timeout_s):
        got = []
        t0 = time.monotonic()
        sub = self.node.create_subscription(msg_type, topic, lambda m: got.append((time.monotonic(), m)), qos)
        self.spin_until(lambda: got, timeout_s)
        self.node.destroy_subscription(sub)
        return (got[0][1], got[0][0] - t0) if got else (None, None)

    def call(self, client, request, timeout_s):
        """One call; on timeout the pending request is dropped (a reply that comes later is
        ignored by rclpy). Returns (reply or None, seconds)."""
        t0 = time.monotonic()
        fut = client.call_async(request)
        self.spin_until(fut.done, timeout_s)
        dt = time.monotonic() - t0
        if not fut.done():
            client.remove_pending_request(fut)
            return None, dt
        return fut.result(), dt


def call_summary(reply, dt):
    if reply is None:
        return {"replied": False, "s": dt}
    out = {"replied": True, "s": dt, "success": reply.success, "message": reply.message}
    if hasattr(reply, "trajectory"):
        out["points"] = len(reply.trajectory.points)
    return out


def param_value(v):
    """An rcl_interfaces/ParameterValue as [type name, value]."""
    from rcl_interfaces.msg import ParameterType as T
    by_type = {T.PARAMETER_BOOL: ("bool", v.bool_value), T.PARAMETER_INTEGER: ("integer", v.integer_value),
               T.PARAMETER_DOUBLE: ("double", v.double_value), T.PARAMETER_STRING: ("string", v.string_value),
               T.PARAMETER_DOUBLE_ARRAY: ("double_array", list(v.double_array_value)),
               T.PARAMETER_INTEGER_ARRAY: ("integer_array", list(v.integer_array_value)),
               T.PARAMETER_STRING_ARRAY: ("string_array", list(v.string_array_value)),
               T.PARAMETER_BOOL_ARRAY: ("bool_array", list(v.bool_array_value))}
    return list(by_type.get(v.type, ("not_set", None)))


def endpoint_type_hashes(node):
    """The REP 2011 type hash of each endpoint as rmw_fastrtps_cpp reads it from the
    endpoint's USER_DATA (what `ros2 topic info -v` prints), for our nodes' topics and the
    plan_path service's DDS topics (no_mangle: the raw rq/ and rr/ names), rclpy's own
    client among them."""
    def infos(get, topic, no_mangle=False):
        return [{"node": i.node_name, "type": i.topic_type, "hash": str(i.topic_type_hash)}
                for i in get(topic, no_mangle=no_mangle)]
    pubs, subs = node.get_publishers_info_by_topic, node.get_subscriptions_info_by_topic
    return {
        "planned_trajectory": infos(pubs, "/planned_trajectory"),
        "reference_path": infos(pubs, "/reference_path"),
        "path_metrics": infos(pubs, "/path_metrics"),
        "parameter_events": infos(pubs, "/parameter_events"),
        "rosout": infos(pubs, "/rosout"),
        "clock": infos(subs, "/clock"),
        "plan_request_readers": infos(subs, "rq/plan_pathRequest", True),
        "plan_request_writers": infos(pubs, "rq/plan_pathRequest", True),
        "plan_reply_writers": infos(pubs, "rr/plan_pathReply", True),
    }


def parameter_scenario(peer, plan, timeout_s):
    """What `ros2 param list / get / describe / set` do, with the rcl_interfaces services of
    each node, and /parameter_events."""
    from rcl_interfaces.msg import Parameter, ParameterValue, ParameterType, ParameterEvent
    from rcl_interfaces.srv import (ListParameters, GetParameters, GetParameterTypes, DescribeParameters,
                                    SetParameters)
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from uv_print_msgs.srv import PlanPath
    node = peer.node
    out = {}
    events = []
    node.create_subscription(ParameterEvent, "/parameter_events", events.append,
                             QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))

    def call(srv_type, name, request):
        client = node.create_client(srv_type, name)
        found = client.wait_for_service(timeout_sec=20)
        reply, _ = peer.call(client, request, timeout_s) if found else (None, 0.0)
        node.destroy_client(client)
        return reply

    for n in ("planner", "evaluator", "cnc_importer"):
        reply = call(ListParameters, f"/{n}/list_parameters", ListParameters.Request())
        out[f"{n}_names"] = sorted(reply.result.names) if reply else None
    names = ["default_method", "timing", "robot_params", "service_mapping"]
    reply = call(GetParameters, "/planner/get_parameters", GetParameters.Request(names=names))
    out["get"] = {k: param_value(v) for k, v in zip(names, reply.values)} if reply else None
    reply = call(GetParameterTypes, "/planner/get_parameter_types", GetParameterTypes.Request(names=names))
    out["types"] = list(reply.types) if reply else None
    reply = call(DescribeParameters, "/planner/describe_parameters", DescribeParameters.Request(names=names))
    out["describe"] = [d.name for d in reply.descriptors] if reply else None

    def set_one(name, value):
        p = Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=value))
        reply = call(SetParameters, "/planner/set_parameters", SetParameters.Request(parameters=[p]))
        return {"successful": reply.results[0].successful, "reason": reply.results[0].reason} if reply else None

    out["set_method"] = set_one("default_method", "move")
    reply, dt = peer.call(plan, PlanPath.Request(), timeout_s)
    out["empty_after_set"] = call_summary(reply, dt)
    reply = call(GetParameters, "/planner/get_parameters", GetParameters.Request(names=["default_method"]))
    out["get_after_set"] = param_value(reply.values[0]) if reply else None
    out["set_bad_method"] = set_one("default_method", "teleport")
    out["set_startup_only"] = set_one("robot_params", "/tmp/other_robot.yaml")
    out["set_back"] = set_one("default_method", "gail-sac")
    peer.spin_until(lambda: any(e.node == "/planner" and e.changed_parameters for e in events), 5)
    out["events"] = [{"node": e.node, "changed": [[p.name, param_value(p.value)] for p in e.changed_parameters]}
                     for e in events]
    return out


def scenario(args, res):
    time.sleep(args.late_s)  # the reader below joins late
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy, DurabilityPolicy, HistoryPolicy
    from nav_msgs.msg import Path
    from geometry_msgs.msg import PoseStamped
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
    from uv_print_msgs.msg import PathMetrics
    from uv_print_msgs.srv import PlanPath, EvaluatePath, ImportCnc

    rclpy.init()
    peer = Peer()
    node = peer.node
    res["rmw"] = rclpy.get_rmw_implementation_identifier() if hasattr(rclpy, "get_rmw_implementation_identifier") \
        else os.environ.get("RMW_IMPLEMENTATION")

    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                         history=HistoryPolicy.KEEP_LAST)
    ref, dt = peer.take_one(Path, "/reference_path", latched, 20)
    res["late_join_s"] = dt
    res["reference"] = {"frame_id": ref.header.frame_id, "poses": nodes.pose_list(ref)} if ref else None

    metrics = []
    node.create_subscription(PathMetrics, "/path_metrics", metrics.append, 10)

    plan = node.create_client(PlanPath, "/plan_path")
    t0 = time.monotonic()
    res["plan_service_found"] = plan.wait_for_service(timeout_sec=20)
    res["plan_service_found_s"] = time.monotonic() - t0

    # `ros2 node info`'s view: the services each node lists as its own (from
    # ros_discovery_info), waited for up to 10 s after the service was found
    def node_services():
        out = {}
        for n in ("planner", "evaluator", "cnc_importer"):
            try:
                out[n] = sorted(name for name, _ in node.get_service_names_and_types_by_node(n, "/"))
            except Exception as e:  # node not (yet) in the graph
                out[n] = [f"error: {e}"]
        return out
    deadline = time.monotonic() + 10
    while True:
        services = node_services()
        if "/plan_path" in services["planner"] or time.monotonic() > deadline:
            break
        rclpy.spin_once(node, timeout_sec=0.2)
    res["node_services"] = services

    calls = {}
    # the first call may race the reply reader's matching on the server's side: one retry,
    # counted
    reply, dt = peer.call(plan, PlanPath.Request(method="gail-sac"), args.timeout_s)
    calls["first_attempt_replied"] = reply is not None
    if reply is None:
        reply, dt = peer.call(plan, PlanPath.Request(method="gail-sac"), args.timeout_s)
    calls["gail_sac"] = call_summary(reply, dt)
    if reply is not None:
        res["gail_sac_trajectory"] = {"joint_names": list(reply.trajectory.joint_names),
                                      "positions": [list(p.positions) for p in reply.trajectory.points]}

    reply, dt = peer.call(plan, PlanPath.Request(method="move"), args.timeout_s)
    calls["move"] = call_summary(reply, dt)
    if reply is not None:
        res["trajectory"] = {
            "frame_id": reply.trajectory.header.frame_id,
            "joint_names": list(reply.trajectory.joint_names),
            "positions": [list(p.positions) for p in reply.trajectory.points],
        }
        move_traj = reply.trajectory
    else:
        move_traj = None

    # empty request: the node's default method on the latest /reference_path
    reply, dt = peer.call(plan, PlanPath.Request(), args.timeout_s)
    calls["empty"] = call_summary(reply, dt)
    # refused requests: success = false with a reason
    bad_q = PlanPath.Request(method="move")
    bad_q.reference.header.frame_id = "base_link"
    ps = PoseStamped()
    ps.header.frame_id = "base_link"
    ps.pose.orientation.w = 0.0
    bad_q.reference.poses = [ps]
    wrong_frame = PlanPath.Request(method="move")
    wrong_frame.reference.header.frame_id = "map"
    wrong_frame.reference.poses = [PoseStamped()]
    for key, req in [("unknown_method", PlanPath.Request(method="bogus")), ("bad_quaternion", bad_q),
                     ("wrong_frame", wrong_frame)]:
        reply, dt = peer.call(plan, req, 20)
        calls[key] = call_summary(reply, dt)

    # the benchmark, on a quiet server (before the lost replies and the second stack below)
    if args.bench:
        times, lost, points, in_order = [], 0, set(), []
        for _ in range(args.bench):
            reply, dt = peer.call(plan, PlanPath.Request(method=args.bench_method), args.timeout_s)
            if reply is None:
                lost += 1
                if lost >= 3 and not times:
                    break  # replies do not come back: no use waiting out every call
                continue
            times.append(dt)
            in_order.append(round(1e3 * dt, 1))
            points.add(len(reply.trajectory.points))
        times.sort()
        res["bench"] = {"method": args.bench_method, "calls": args.bench, "replies": len(times), "lost": lost,
                        "points": sorted(points), "times_ms": in_order}
        if times:
            res["bench"].update({
                "p50_ms": 1e3 * times[len(times) // 2],
                "p99_ms": 1e3 * times[min(len(times) - 1, int(0.99 * len(times)))],
                "min_ms": 1e3 * times[0], "max_ms": 1e3 * times[-1]})

    # a client that gave up on a call (timeout far below the planning time) calls again
    reply, dt = peer.call(plan, PlanPath.Request(method="gail-sac"), 0.001)
    calls["timed_out"] = call_summary(reply, dt)
    reply, dt = peer.call(plan, PlanPath.Request(method="move"), args.timeout_s)
    calls["after_timeout"] = call_summary(reply, dt)
    reply, dt = peer.call(plan, PlanPath.Request(method="move"), args.timeout_s)
    calls["after_timeout_2"] = call_summary(reply, dt)
    # a client that leaves right after its request: its reply has no reader any more (lost);
    # the next call of another client is served all the same
    gone = node.create_client(PlanPath, "/plan_path")
    gone.wait_for_service(timeout_sec=10)
    peer.spin_until(lambda: False, 0.5)  # its reply reader matched on the server's side
    gone.call_async(PlanPath.Request(method="gail-sac"))
    peer.spin_until(lambda: False, 0.05)
    node.destroy_client(gone)
    reply, dt = peer.call(plan, PlanPath.Request(method="move"), args.timeout_s)
    calls["after_lost_reply"] = call_summary(reply, dt)
    res["plan_calls"] = calls

    # a second client at once: both get their own replies
    plan2 = node.create_client(PlanPath, "/plan_path")
    plan2.wait_for_service(timeout_sec=10)
    f1 = plan.call_async(PlanPath.Request(method="move"))
    f2 = plan2.call_async(PlanPath.Request(method="gail-sac"))
    peer.spin_until(lambda: f1.done() and f2.done(), args.timeout_s)
    res["two_clients"] = {
        "first": call_summary(f1.result(), 0.0) if f1.done() else {"replied": False},
        "second": call_summary(f2.result(), 0.0) if f2.done() else {"replied": False},
    }

    # an rmw_cyclonedds-style client (another process, Eclipse Cyclone DDS) and this rclpy
    # client call the same server at the same time
    if args.cyclone_python:
        env = {k: v for k, v in os.environ.items()
               if k not in ("LD_LIBRARY_PATH", "PYTHONPATH", "AMENT_PREFIX_PATH", "VIRTUAL_ENV")}
        env["PYTHONPATH"] = args.cyclone_pythonpath
        cy_out = os.path.join(args.out, "cyclone_client.json")
        cy = subprocess.Popen([args.cyclone_python, os.path.join(HERE, "stock_peer_cyclone.py"), "--calls", "6",
                               "--out", cy_out], env=env, stdout=open(os.path.join(args.out, "cyclone_client.log"), "w"),
                              stderr=subprocess.STDOUT)
        mixed = []
        while cy.poll() is None and len(mixed) < 40:
            reply, dt = peer.call(plan, PlanPath.Request(method="gail-sac" if len(mixed) % 2 else "move"),
                                  args.timeout_s)
            mixed.append(call_summary(reply, dt))
        try:
            cy.wait(150)
        except subprocess.TimeoutExpired:
            cy.kill()
        try:
            with open(cy_out) as f:
                cyclone = json.load(f)
        except (OSError, ValueError) as e:
            cyclone = {"error": f"no result from the Cyclone client: {e}"}
        res["mixed"] = {"rclpy": mixed, "cyclone": cyclone}
        # the first call after the Cyclone client's process is gone (the rclpy reply reader
        # first gets the Cyclone client's replies in full: a longer wait, measured)
        reply, dt = peer.call(plan, PlanPath.Request(method="gail-sac"), max(args.timeout_s, 60.0))
        res["after_cyclone_left"] = call_summary(reply, dt)

    res["parameters"] = parameter_scenario(peer, plan, args.timeout_s)
    res["type_hashes"] = endpoint_type_hashes(node)

    ev = node.create_client(EvaluatePath, "/evaluate_path")
    res["evaluate_found"] = ev.wait_for_service(timeout_sec=10)
    if move_traj is not None:
        reply, dt = peer.call(ev, EvaluatePath.Request(trajectory=move_traj), args.timeout_s)
        res["evaluate"] = call_summary(reply, dt)
        if reply is not None:
            res["evaluate"]["compared_points"] = reply.metrics.compared_points
            res["evaluate"]["max_position_error_mm"] = reply.metrics.max_position_error_mm
    bad = JointTrajectory(points=[JointTrajectoryPoint(positions=[0.0] * 5)])
    reply, dt = peer.call(ev, EvaluatePath.Request(trajectory=bad), 20)
    res["evaluate_malformed"] = call_summary(reply, dt)

    imp = node.create_client(ImportCnc, "/import_cnc")
    imp.wait_for_service(timeout_sec=10)
    reply, dt = peer.call(imp, ImportCnc.Request(file="/nonexistent/part.nc"), 20)
    res["import_missing"] = call_summary(reply, dt)

    peer.spin_until(lambda: metrics, 20)
    res["path_metrics"] = {"compared_points": metrics[-1].compared_points,
                           "max_position_error_mm": metrics[-1].max_position_error_mm,
                           "count": len(metrics),
                           "methods": sorted({m.method for m in metrics})} if metrics else None

    node.destroy_node()
    rclpy.shutdown()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin-dir", required=True)
    ap.add_argument("--cnc-file", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--service-mapping", default="",
                    help="the nodes' service_mapping parameter; empty = the nodes' default")
    ap.add_argument("--bench", type=int, default=20)
    ap.add_argument("--cyclone-python", default="",
                    help="a Python with Eclipse Cyclone DDS: also call /plan_path from an rmw_cyclonedds-style "
                         "client at the same time")
    ap.add_argument("--cyclone-pythonpath", default="", help="PYTHONPATH for --cyclone-python (.deps/pydeps)")
    ap.add_argument("--bench-method", default="gail-sac")
    ap.add_argument("--timeout-s", type=float, default=30.0)
    ap.add_argument("--late-s", type=float, default=2.0)
    args = ap.parse_args()
    if os.environ.get("UV_PRINT_IN_NETNS") != "1":
        sys.exit("stock_peer.py: run me through tests/ros/netns.sh (DDS must stay in a private namespace)")
    if os.environ.get("RMW_IMPLEMENTATION") != "rmw_fastrtps_cpp":
        sys.exit("stock_peer.py: source .deps/ros2-venv/env.sh first (RMW_IMPLEMENTATION=rmw_fastrtps_cpp)")
    os.makedirs(args.out, exist_ok=True)
    res = {"service_mapping": args.service_mapping or "(default)"}
    procs = start_nodes(args.bin_dir, args.cnc_file, args.out, args.service_mapping)
    try:
        scenario(args, res)
    except Exception as e:  # reported in the JSON; the Rust test fails on it
        import traceback
        res["error"] = f"{type(e).__name__}: {e}"
        res["traceback"] = traceback.format_exc()
    finally:
        res["exit_codes"] = nodes.stop_nodes(procs)
        with open(os.path.join(args.out, "result.json"), "w") as f:
            json.dump(res, f)
    print(json.dumps({k: v for k, v in res.items() if k not in ("reference", "trajectory", "gail_sac_trajectory")},
                     indent=1))


if __name__ == "__main__":
    main()
