#!/usr/bin/env bash
# The paper's algorithm comparison (Table 3, Figs. 7 and 9; issue 21 item 5): SAC, BC-SAC,
# GAIL-SAC and HER-SAC, three seeds each, on the same budget, the same task and the same
# recipe per environment, from scratch:
#   - Reacher (paper §5.3): params/rl/reacher.yaml, 600 episodes of 50 steps (the paper's);
#   - printing, the windshield as `uv_print import` makes it by default:
#     params/rl/compare_print.yaml, 3,000 episodes (the paper's "3000 training epochs").
# The budget is the paper's, in episodes; every run also logs its env steps and wall time,
# which differ by algorithm (a printing episode ends at its first step past the error limit).
#
#   bash scripts/compare_rl.sh            # every run not yet shipped, two at a time
#   JOBS=1 bash scripts/compare_rl.sh     # one at a time
#   ONLY="print:her-sac" bash scripts/compare_rl.sh   # a subset (env:algo, space-separated)
#   SEEDS="3" bash scripts/compare_rl.sh              # some seeds only (default "1 2 3")
#   UV_PRINT_BIN=path/to/uv_print bash scripts/compare_rl.sh   # train with that binary
#
# Each run trains in runs/compare/<env>/<algo>/seed<S>/ (git-ignored) with 1 torch thread
# and 1 environment thread, so a run is deterministic for its seed; an interrupted run
# (Ctrl-C, SIGTERM to the script or to the run) checkpoints and goes on from its checkpoint
# when the script is run again (a resumed run starts its replay buffer afresh, so it is not
# bit-identical to an uninterrupted one; rows logged after its last checkpoint are dropped). A finished run ships its logs as
# policies/compare/<env>_<algo>_seed<S>.csv (rewards; for the printing runs `_eval.csv`
# beside it, the whole-path evaluations during training, and `_final.json`, the final
# policy's); a run whose log shipped is not run again.
# `uv_print demo` draws the figures and the table from those logs.
set -euo pipefail
cd "$(dirname "$0")/.."
JOBS=${JOBS:-2}
ONLY=${ONLY:-}
SEEDS=${SEEDS:-1 2 3}
run=runs/compare
ship=policies/compare
# UV_PRINT_BIN: a built uv_print to train with (default: build target/release/uv_print now)
bin=${UV_PRINT_BIN:-}
if [ -z "$bin" ]; then
    cargo build --release --locked --bin uv_print
    bin=target/release/uv_print
fi
mkdir -p "$run" "$ship"
ref=$run/windshield/ref.json
mkdir -p "$(dirname "$ref")"
if [ ! -f "$ref" ]; then
    "$bin" import crates/uv_toolpath/tests/fixtures/windshield/windshield.nc --out "$ref"
fi

# A printing run's final policy (no selection), planned over the whole part as `uv_print
# plan` does and evaluated: policies/compare/<name>_final.json (`uv_print evaluate --json`).
final_eval() {
    local algo=$1 out=$2 name=$3 method
    case $algo in
        gail-sac) method=gail-sac ;;
        bc-sac) method=bc ;;
        *) method=sac ;; # sac, her-sac: a SAC actor
    esac
    [ -f "$ship/${name}_final.json" ] && return 0
    if [ ! -f "$out/policy.safetensors" ]; then
        echo "compare_rl: $name: no final policy in $out to evaluate" >&2
        return 0
    fi
    "$bin" plan --reference "$ref" --method "$method" --policy "$out/policy.safetensors" \
        --allow-issues --out "$out/final_traj.json" > "$out/final_plan.log" 2>&1
    "$bin" evaluate --reference "$ref" --trajectory "$out/final_traj.json" --json \
        > "$ship/${name}_final.json.tmp"
    mv "$ship/${name}_final.json.tmp" "$ship/${name}_final.json"
}

run_one() {
    set -euo pipefail
    local env=$1 algo=$2 seed=$3
    local name=${env}_${algo//-/_}_seed${seed}
    local out=$run/$env/$algo/seed$seed
    if [ -f "$ship/$name.csv" ]; then
        echo "compare_rl: $name shipped, skipped"
        if [ "$env" = print ]; then final_eval "$algo" "$out" "$name"; fi
        return 0
    fi
    local episodes args=(--env "$env" --algo "$algo" --seed "$seed" --out "$out")
    case $env in
        reacher) episodes=600 args+=(--params params/rl/reacher.yaml) ;;
        print) episodes=3000 args+=(--params params/rl/compare_print.yaml --reference "$ref") ;;
    esac
    args+=(--episodes "$episodes")
    if [ -f "$out/checkpoint/state.json" ]; then
        args+=(--resume "$out/checkpoint")
    fi
    mkdir -p "$out"
    echo "compare_rl: $name started $(date -u +%H:%M:%S)"
    if ! nice -n 10 "$bin" train "${args[@]}" > "$out/train.log" 2>&1; then
        echo "compare_rl: $name failed, see $out/train.log" >&2
        return 1
    fi
    local last=""
    if [ -f "$out/rewards.csv" ]; then
        last=$(tail -n 1 "$out/rewards.csv" | cut -d, -f1)
    fi
    if ! [[ "$last" =~ ^[0-9]+$ ]] || [ "$last" -lt "$episodes" ]; then
        echo "compare_rl: $name stopped at episode $last (not shipped; run again to go on)"
        return 0
    fi
    if [ -f "$out/eval.csv" ]; then
        cp "$out/eval.csv" "$ship/${name}_eval.csv.tmp"
        mv "$ship/${name}_eval.csv.tmp" "$ship/${name}_eval.csv"
    fi
    if [ "$env" = print ]; then final_eval "$algo" "$out" "$name"; fi
    cp "$out/rewards.csv" "$ship/$name.csv.tmp"
    mv "$ship/$name.csv.tmp" "$ship/$name.csv"
    echo "compare_rl: $name shipped $(date -u +%H:%M:%S)"
}
export -f run_one final_eval
export run ship bin ref

for env in reacher print; do
    for algo in gail-sac sac bc-sac her-sac; do
        if [ -n "$ONLY" ] && [[ " $ONLY " != *" $env:$algo "* ]]; then
            continue
        fi
        for seed in $SEEDS; do
            echo "$env $algo $seed"
        done
    done
done | xargs -P "$JOBS" -L 1 bash -c 'run_one "$@"' _ &
xargs_pid=$!
# Ctrl-C or SIGTERM to the script: no further run starts, every running one checkpoints
# and stops (its log is not shipped), then the script exits
stop() {
    trap - TERM INT
    kill "$xargs_pid" 2> /dev/null || true
    pkill -TERM -f -- "--out $run/" || true
    while pgrep -f -- "--out $run/" > /dev/null; do sleep 1; done
    exit 143
}
trap stop TERM INT
wait "$xargs_pid"
