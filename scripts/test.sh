#!/usr/bin/env bash
# The test command of the README: set-up, then every test of the workspace.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
# the stock ROS 2 client stack (rclpy over rmw_fastrtps_cpp) for tests/ros/tests/stock_peer.rs
bash scripts/ros2_venv.sh
# One libtorch thread per test process: the tests run in parallel on 2 cores.
export OMP_NUM_THREADS="${OMP_NUM_THREADS:-1}"
cargo test --workspace --locked
