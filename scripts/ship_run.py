#!/usr/bin/env python3
"""Copy a finished `uv_print train` run into policies/: the policy (printing runs), its
metadata with a repository-relative reference, and the reward log as block means.

    python3 scripts/ship_run.py RUN_DIR NAME [--block N] [--recipe TEXT] [--policy FILE]

writes policies/NAME.safetensors + NAME.json (when RUN_DIR has a policy) and
policies/training/NAME.csv: the run's rewards.csv averaged over blocks of N episodes
(default: 1 for runs of at most 2,000 episodes, else so that about 1,000 rows remain), with
the same columns (episode = last episode of the block; success = the block's success rate).
--recipe replaces the metadata's `recipe` (a staged recipe: say which files, in which order);
--policy ships FILE (with FILE's .json beside it) instead of RUN_DIR/policy.safetensors, e.g. a
checkpoint's actor, and then keeps only the log rows up to that checkpoint's episode. A resumed
run's log can repeat episodes after its resume point: the later rows win. The run's whole-path
evaluations (RUN_DIR/eval.csv, `train.eval_every_env_steps`) go to policies/training/NAME_eval.csv,
up to the shipped episode; --checkpoint DIR also copies a training checkpoint (all networks, so
that training can go on from the shipped policy) to policies/training/NAME_checkpoint/.
"""
import csv
import json
import shutil
import sys
from pathlib import Path

REFERENCE = ("crates/uv_toolpath/tests/fixtures/windshield/windshield.nc "
             "(uv_print import, params/toolpath.yaml)")


def main():
    args = sys.argv[1:]
    def option(name, convert=str):
        if name not in args:
            return None
        k = args.index(name)
        value = convert(args[k + 1])
        del args[k:k + 2]
        return value

    block = option("--block", int)
    recipe = option("--recipe")
    policy_file = option("--policy", Path)
    checkpoint = option("--checkpoint", Path)
    if len(args) != 2:
        sys.exit(__doc__)
    run, name = Path(args[0]), args[1]
    repo = Path(__file__).resolve().parent.parent
    out = repo / "policies"
    (out / "training").mkdir(parents=True, exist_ok=True)
    policy = policy_file or run / "policy.safetensors"
    last_episode = None
    if policy.exists():
        shutil.copyfile(policy, out / f"{name}.safetensors")
        meta = json.loads(policy.with_suffix(".json").read_text())
        meta["reference"] = REFERENCE
        if recipe:
            meta["recipe"] = recipe
        if policy_file:
            last_episode = int(meta["episodes"])
        (out / f"{name}.json").write_text(json.dumps(meta, indent=2) + "\n")
    with open(run / "rewards.csv", newline="") as f:
        by_episode = {}
        for r in csv.DictReader(f):
            by_episode[int(r["episode"])] = r  # later rows (after a resume) win
    rows = [by_episode[e] for e in sorted(by_episode)
            if last_episode is None or e <= last_episode]
    if not rows:
        sys.exit(f"{run}/rewards.csv has no episodes")
    if block is None:
        block = 1 if len(rows) <= 2000 else max(1, len(rows) // 1000)
    cols = list(rows[0].keys())
    with open(out / "training" / f"{name}.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for i in range(0, len(rows), block):
            chunk = rows[i:i + block]
            last = chunk[-1]
            mean = lambda c: sum(float(r[c]) for r in chunk) / len(chunk)
            w.writerow([
                last["episode"],
                f"{mean('reward'):.6f}",
                f"{mean('length'):.2f}",
                f"{mean('success'):.3f}" if block > 1 else last["success"],
                last["env_steps"],
                last["wall_s"],
                last["omega"],
                last["alpha"],
            ])
    evals = run / "eval.csv"
    if evals.exists():
        with open(evals, newline="") as f:
            by_steps = {}
            for r in csv.DictReader(f):
                if last_episode is None or int(r["episode"]) <= last_episode:
                    by_steps[int(r["env_steps"])] = r  # later rows (after a resume) win
        with open(out / "training" / f"{name}_eval.csv", "w", newline="") as f:
            if by_steps:
                w = csv.DictWriter(f, fieldnames=list(next(iter(by_steps.values())).keys()))
                w.writeheader()
                for k in sorted(by_steps):
                    w.writerow(by_steps[k])
    if checkpoint:
        dest = out / "training" / f"{name}_checkpoint"
        if dest.exists():
            shutil.rmtree(dest)
        shutil.copytree(checkpoint, dest)
    print(f"{name}: {len(rows)} episodes, blocks of {block}")


if __name__ == "__main__":
    main()
