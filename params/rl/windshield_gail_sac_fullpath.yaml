# Stage 3 of the shipped GAIL-SAC policy (policies/windshield_gail_sac): stage 2 with DAgger
# rolling the policy out over the *whole* part (3,811 steps, from the first point) instead of
# two 512-step windows, so that the relabelled states are the ones the deployed rollout visits.
# Resumed from stage 2's checkpoint (episode 9,800):
#   uv_print train --env print --algo gail-sac --episodes 13200 --seed 1 \
#     --params params/rl/windshield_gail_sac_fullpath.yaml --reference ws/ref.json \
#     --resume runs/gail_sac/checkpoint --out runs/gail_sac
# The shipped policy is the checkpoint at episode 13,200 (how it was chosen: docs/rl.md,
# "The shipped GAIL-SAC").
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
  p_start_in_turns: 0.3      # stage 2 on: 30 % of windows and DAgger rollouts start in a turn
  turn_min_deg: 0.5
expert:
  augment_copies: 4
  augment_noise_rad: 3.0e-4
dagger:
  every_env_steps: 2000
  rollouts: 1
  horizon: 4000              # stage 3: ≥ the path's 3,811 steps = one rollout over the whole part
  stop_error_mm: 50.0
  max_pairs: 200000
train:
  n_envs: 2
  env_threads: 1
  torch_threads: 1
  checkpoint_every: 100
