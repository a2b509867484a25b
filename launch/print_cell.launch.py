"""The uv_print cell for users with ROS 2 (Jazzy) installed:

    ros2 launch launch/print_cell.launch.py [params_file:=params/cell.yaml] [namespace:=/cell1]
        [bin_dir:=target/release] [cnc_file:=PART] [log_level:=info]

Starts cnc_importer, planner, evaluator and kuka_bridge (built-in RSI simulator per
params/cell.yaml) as plain executables (they are Cargo binaries, not colcon packages).
"""
import os

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.actions import ExecuteProcess

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
NODES = ["cnc_importer", "planner", "evaluator", "kuka_bridge"]


def _nodes(context):
    cfg = {k: context.launch_configurations[k] for k in ("params_file", "namespace", "bin_dir", "cnc_file", "log_level")}
    actions = []
    for name in NODES:
        cmd = [os.path.join(cfg["bin_dir"], name), "--ros-args", "--params-file", cfg["params_file"],
               "--log-level", cfg["log_level"]]
        if cfg["namespace"]:
            cmd += ["-r", f"__ns:={cfg['namespace']}"]
        if name == "cnc_importer" and cfg["cnc_file"]:
            cmd += ["-p", f"cnc_file:={cfg['cnc_file']}"]
        actions.append(ExecuteProcess(cmd=cmd, name=name, cwd=REPO, output="screen",
                                      additional_env={"UV_PRINT_ROOT": REPO}, sigterm_timeout="10"))
    return actions


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument("params_file", default_value=os.path.join(REPO, "params", "cell.yaml")),
        DeclareLaunchArgument("namespace", default_value=""),
        DeclareLaunchArgument("bin_dir", default_value=os.path.join(REPO, "target", "release")),
        DeclareLaunchArgument("cnc_file", default_value=""),
        DeclareLaunchArgument("log_level", default_value="info"),
        OpaqueFunction(function=_nodes),
    ])
