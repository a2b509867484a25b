#!/usr/bin/env bash
# The main job of the README. Until `uv_print demo` lands (issue 9), it is a kinematics
# round trip on the shipped KR210 model: random joint vectors inside the limits → FK →
# all closed-form IK solutions → FK again.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cargo run --release --locked --bin uv_print -- roundtrip "$@"
