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
    except Exception as e:  # reported in the JSON
        res["error"] = f"{type(e).__name__}: {e}"
    with open(args.out, "w") as f:
        json.dump(res, f)


if __name__ == "__main__":
    main()
