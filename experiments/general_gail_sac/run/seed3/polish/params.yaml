sac:
  hidden:
  - 256
  - 256
  lr_actor: 0.0002
  lr_critic: 0.0002
  lr_alpha: 0.0004
  gamma: 0.95
  tau: 0.005
  batch_size: 256
  buffer_size: 200000
  learning_starts: 1000
  train_every: 1
  gradient_steps: 1
  init_alpha: 0.01
  target_entropy: -30.0
  actor_ema: 0.999
  actor_warmup_steps: 5000
gail:
  n_gail: 1000000
  lr_disc: 0.0004
  disc_steps: 1
  reward_coef: 0.0
  label_smoothing: 0.0
  negatives: replay
bc:
  n_bc: 1000000
  weight: 10.0
her:
  k_future: 4
reacher:
  start_deg:
  - 0.0
  - -90.0
  - 90.0
  - 0.0
  - 90.0
  - 0.0
  episode_steps: 50
  tolerance_m: 0.05
  hold_steps: 5
  max_step_rad:
  - 0.06
  - 0.06
  - 0.06
  - 0.1
  - 0.1
  - 0.1
  target_offset_deg:
  - 60.0
  - 25.0
  - 25.0
  - 0.0
  - 30.0
  - 0.0
print:
  w_position_per_mm: 1.0
  w_orientation_per_deg: 1.0
  w_completion: 0.1
  horizon: 64
  corr_rad_per_m:
  - 1.5
  - 1.5
  - 1.5
  - 1.5
  - 1.5
  - 1.5
  rot_length_m: 2.0
  min_step_m: 0.001
  max_error_mm: 20.0
  max_error_deg: 10.0
  start_noise_rad: 0.0002
  p_start_at_rest: 0.1
  p_start_in_turns: 0.5
  turn_min_deg: 0.5
  turn_min_correction: 0.0
  observation: relative
expert:
  augment_copies: 4
  augment_noise_rad: 0.0003
  reacher_demos: 100
dagger:
  every_env_steps: 2000
  rollouts: 1
  horizon: 8000
  stop_error_mm: 50.0
  max_pairs: 80000
  replace: oldest
train:
  n_envs: 2
  env_threads: 1
  torch_threads: 1
  checkpoint_every: 100
  eval_every_env_steps: 4000
  select: parts_geometric_mean
