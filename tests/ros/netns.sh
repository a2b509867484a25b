#!/usr/bin/env bash
# Runs a command inside a private network namespace with only loopback (multicast on), so
# DDS discovery and data never leave this process tree. Every DDS test, demo and benchmark
# of the repository goes through here. Needs root (or unprivileged user namespaces).
#   bash tests/ros/netns.sh CMD [ARGS...]
set -euo pipefail
if [ "${UV_PRINT_IN_NETNS:-}" = "1" ]; then
    exec "$@"
fi
inner='ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo && exec "$@"'
export UV_PRINT_IN_NETNS=1
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
if [ "$(id -u)" = "0" ]; then
    exec unshare -n bash -c "$inner" netns "$@"
else
    exec unshare -r -n bash -c "$inner" netns "$@"
fi
