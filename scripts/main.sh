#!/usr/bin/env bash
# The main job of the README: `uv_print demo` on the shipped windshield part — import the
# CNC file, plan it with every method, evaluate each with the same evaluator, print one
# table beside the paper's figures and write a report folder (default out/demo).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cargo run --release --locked --bin uv_print -- demo "$@"
