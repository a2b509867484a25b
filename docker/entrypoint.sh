#!/usr/bin/env bash
# ROS 2 Jazzy + uv_print_msgs in the environment, then the command (default: uv_print cell).
set -e
# shellcheck disable=SC1091
source /opt/ros/jazzy/setup.bash
# shellcheck disable=SC1091
source /opt/uv_print_msgs/setup.bash
exec "$@"
