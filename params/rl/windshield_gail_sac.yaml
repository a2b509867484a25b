# Recipe of the shipped windshield policies (policies/windshield_{gail_sac,bc_sac,sac}):
#   uv_print import crates/uv_toolpath/tests/fixtures/windshield/windshield.nc --out ws/ref.json
#   uv_print train --env print --algo gail-sac --episodes 7976 --seed 1 \
#     --params params/rl/windshield_gail_sac.yaml --reference ws/ref.json --out runs/gail_sac
# That is stage 1 of the shipped GAIL-SAC policy; stages 2 and 3 resume it with
# windshield_gail_sac_turns.yaml (to episode 9,800) and windshield_gail_sac_fullpath.yaml (to
# 13,200; the commands are in those files, the figures in docs/rl.md). BC-SAC and SAC are
# this file alone:
#   uv_print train --env print --algo bc-sac --episodes 100000 --seed 1 ... --out runs/bc_sac
#   uv_print train --env print --algo sac --episodes 16722 --seed 1 ... --out runs/sac
#   python3 scripts/ship_run.py runs/bc_sac windshield_bc_sac   # (and the others; GAIL-SAC's
#   stage-3 checkpoint was shipped with --policy and --recipe, see docs/rl.md)
# The expert is planned by the print-grade planner (--expert-method optimal, the default,
# params/planner.yaml). The GAIL-SAC and SAC runs were stopped by SIGINT after 2,400 s and
# 900 s, at episode 7,976 / 295,982 env steps and 16,722 / 143,988; `--episodes N` stops at
# the first step that completes episode N, so a rerun matches them up to the few steps
# between that and the signal. BC-SAC ran to its 100,000 episodes (145,750 env steps). 1 torch
# thread and 1 environment thread: a run is deterministic for a given seed and episode count.
# Keys: uv_rl::params::RlParams; the reasoning behind each is in docs/rl.md.
sac:
  hidden: [256, 256]
  lr_actor: 4.0e-4      # paper §5.1
  lr_critic: 4.0e-4
  lr_alpha: 4.0e-4
  gamma: 0.95
  tau: 0.005
  batch_size: 256       # the paper's "replay buffer 256", read as the mini-batch
  buffer_size: 200000
  learning_starts: 1000
  train_every: 1
  gradient_steps: 1
  init_alpha: 0.01
gail:
  # Eq. 27: ω = 1/(1 + exp(0.05(i − N_GAIL/2))). With N_GAIL far above the episodes a run
  # reaches, ω stays ≈ 1: the actor follows L_GAIL for the whole run and the critic learns
  # Eq. 25 alongside (see docs/rl.md, "what the shipped policy is").
  n_gail: 1000000
  lr_disc: 4.0e-4
  disc_steps: 1
  reward_coef: 0.0
  negatives: replay          # (expert_states was tried: worse, docs/rl.md)
bc:
  n_bc: 1000000
  weight: 10.0
print:
  w_position_per_mm: 1.0     # ∂ (Eq. 25), per mm
  w_orientation_per_deg: 1.0 # ε, per degree
  w_completion: 0.1          # η, on the remaining fraction 1 − C
  horizon: 64
  corr_rad_per_m: [1.5, 1.5, 1.5, 1.5, 1.5, 1.5]
  rot_length_m: 2.0
  min_step_m: 0.001
  max_error_mm: 20.0
  max_error_deg: 10.0
  start_noise_rad: 2.0e-4
  p_start_at_rest: 0.1
expert:
  augment_copies: 4
  augment_noise_rad: 3.0e-4
dagger:
  every_env_steps: 2000
  rollouts: 2
  horizon: 512
  stop_error_mm: 50.0
  max_pairs: 200000
train:
  n_envs: 2
  env_threads: 1
  torch_threads: 1
  checkpoint_every: 100
