#!/usr/bin/env bash
# Issue 19 item 6: opw_kinematics 0.5.5 and uv_kinematics timed in one run.
# Needs Eigen 3 (Debian: libeigen3-dev) and a copy of opw_kinematics 0.5.5's include/
# directory (not in the repository): OPW_INCLUDE=/path/to/opw_kinematics/include.
set -euo pipefail
cd "$(dirname "$0")/../.."
: "${OPW_INCLUDE:?set OPW_INCLUDE to the include/ directory of opw_kinematics 0.5.5}"
out=$(mktemp -d)
for flags in "-O3" "-O3 -march=native"; do
  # shellcheck disable=SC2086
  g++ $flags -DNDEBUG -I "$OPW_INCLUDE" -I /usr/include/eigen3 scripts/bench_opw/bench.cpp -o "$out/bench"
  echo "== opw_kinematics, g++ $flags"
  "$out/bench" | tail -n 3
done
echo "== uv_kinematics, cargo bench (generic x86-64)"
cargo bench -p uv_kinematics --bench kinematics -- --warm-up-time 1 --measurement-time 3 \
  "fk_tcp|ik_all" 2>&1 | grep -E "time:" -B1 | grep -v -E "^--|Benchmarking"
