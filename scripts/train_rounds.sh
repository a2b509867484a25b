#!/usr/bin/env bash
# Training in rounds: each round resumes the previous round's last checkpoint in a new
# process, so the replay buffer, the DAgger pairs and the Adam moments start afresh while
# the networks (actor, its average, critics, discriminator, temperature) and the sampling
# generator carry on; OUT/eval.csv and OUT/best/ run through all rounds (docs/rl.md,
# "Training in rounds").
#
#   scripts/train_rounds.sh FROM_CHECKPOINT OUT ROUNDS EPISODES_PER_ROUND PARAMS REFERENCE [ALGO]
#
# The seed (and, without ALGO, the algorithm) is the checkpoint's own (its state.json).
# e.g. scripts/train_rounds.sh policies/training/windshield_gail_sac_lineage2/checkpoint \
#        runs/rounds 6 600 params/rl/windshield_gail_sac_rounds.yaml ref.json
set -euo pipefail
if [ $# -lt 6 ]; then
    sed -n 2,12p "$0" >&2
    exit 2
fi
from=$1 out=$2 rounds=$3 per_round=$4 params=$5 reference=$6
bin=${UV_PRINT_BIN:-target/release/uv_print}
if [ ! -f "$from/state.json" ]; then
    echo "train_rounds: $from/state.json not found: FROM_CHECKPOINT must be a training checkpoint directory" >&2
    exit 2
fi
mkdir -p "$out"
ckpt=$from
for r in $(seq 1 "$rounds"); do
    # episode, seed and algorithm of the checkpoint (ALGO, if given, overrides the last):
    # a resume seeds its environments and demonstrations with --seed, so it must be the
    # checkpoint's own
    read -r ep seed ckpt_algo < <(python3 -c 'import json,sys; s=json.load(open(sys.argv[1])); print(s["episode"], s["seed"], s["algo"])' "$ckpt/state.json")
    algo=${7:-$ckpt_algo}
    to=$((ep + per_round))
    echo "round $r/$rounds: episodes $ep -> $to from $ckpt" | tee -a "$out/rounds.log"
    "$bin" train --env print --algo "$algo" --episodes "$to" --seed "$seed" --params "$params" \
        --reference "$reference" --resume "$ckpt" --out "$out"
    ckpt=$out/checkpoint
done
