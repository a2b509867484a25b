#!/usr/bin/env bash
# /plan_path round trip on the windshield part from a Cyclone DDS client (100 calls, release
# build), and /reference_path delivery to a late joiner; inside a private network namespace.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release -p cnc_importer -p planner -p evaluator -p kuka_bridge
out=$(mktemp -d)
PYTHONPATH=.deps/pydeps bash tests/ros/netns.sh python3 tests/ros/real_peer.py --bin-dir target/release \
    --cnc-file crates/uv_toolpath/tests/fixtures/windshield/windshield.nc --out "$out" --bench "${1:-100}" \
  | python3 -c 'import json,sys; r=json.load(sys.stdin); print(json.dumps({"late_join_s": r["late_join_s"], "bench": r.get("bench"), "error": r.get("error")}, indent=1))'
