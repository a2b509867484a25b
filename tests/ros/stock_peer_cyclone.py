"""The rmw_cyclonedds-style client that tests/ros/stock_peer.py runs beside its rclpy
(rmw_fastrtps_cpp) client, so that one server of the nodes' default `service_mapping: auto`
answers both forms at once. Eclipse Cyclone DDS for Python (.deps/pydeps), its own process
(two DDS stacks stay out of one process). Writes what it got as JSON to --out.

  python3 stock_peer_cyclone.py --calls 6 --out FILE
"""
import argparse
import json
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import peer  # noqa: E402
import ros_types as T  # noqa: E402


def parameters(dp):
    """`ros2 param list / get / set /planner` as an rmw_cyclonedds_cpp client makes them; the
    planner's default method is set to move and back to what it was (so that the rclpy
    client's parameter scenario, which runs after this process ends, finds it as it was)."""
    def client(service, req, resp):
        return peer.ServiceClient(dp, f"/planner/{service}", req, resp)

    out = {}
    reply, _ = client("list_parameters", T.ListParametersRequest, T.ListParametersResponse).call(
        T.ListParametersRequest(), timeout_s=30, retry_s=2)
    out["names"] = sorted(reply.result.names)
    get = client("get_parameters", T.GetParametersRequest, T.GetParametersResponse)
    reply, _ = get.call(T.GetParametersRequest(names=["default_method", "nope"]), timeout_s=30, retry_s=2)
    out["get"] = [[v.type, v.string_value] for v in reply.values]
    setter = client("set_parameters", T.SetParametersRequest, T.SetParametersResponse)

    def set_string(name, value):
        p = T.Parameter(name=name, value=T.ParameterValue(type=4, string_value=value))
        reply, _ = setter.call(T.SetParametersRequest(parameters=[p]), timeout_s=30, retry_s=2)
        return {"successful": reply.results[0].successful, "reason": reply.results[0].reason}

    out["set_method"] = set_string("default_method", "move")
    reply, _ = get.call(T.GetParametersRequest(names=["default_method"]), timeout_s=30, retry_s=2)
    out["get_after_set"] = reply.values[0].string_value
    out["set_startup_only"] = set_string("robot_params", "/tmp/other_robot.yaml")
    out["set_back"] = set_string("default_method", out["get"][0][1])
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--calls", type=int, default=6)
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    if os.environ.get("UV_PRINT_IN_NETNS") != "1":
        sys.exit("stock_peer_cyclone.py: run me through tests/ros/netns.sh")
    res = {"calls": []}
    try:
        dp = peer.participant()
        plan = peer.ServiceClient(dp, "/plan_path", T.PlanPathRequest, T.PlanPathResponse)
        t_end = time.monotonic() + 120
        for k in range(args.calls):
            method = "move" if k % 2 == 0 else "gail-sac"
            reply, dt = plan.call(T.PlanPathRequest(method=method), timeout_s=max(1.0, t_end - time.monotonic()),
                                  retry_s=10)
            res["calls"].append({"method": method, "success": reply.success, "message": reply.message,
                                 "points": len(reply.trajectory.points), "s": dt,
                                 "joint_names": list(reply.trajectory.joint_names)})
        res["parameters"] = parameters(dp)
    except Exception as e:  # reported in the JSON
        res["error"] = f"{type(e).__name__}: {e}"
    with open(args.out, "w") as f:
        json.dump(res, f)


if __name__ == "__main__":
    main()
