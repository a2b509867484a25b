# Printing-MDP recipe (paper §4.2, §5.4). Keys: uv_rl::params::RlParams.
sac:
  hidden: [256, 256]
  lr_actor: 4.0e-4
  lr_critic: 4.0e-4
  lr_alpha: 4.0e-4
  gamma: 0.95
  tau: 0.005
  batch_size: 256
  buffer_size: 200000
  learning_starts: 1000
  train_every: 1
  gradient_steps: 1
  init_alpha: 0.01
gail:
  n_gail: 1000
  lr_disc: 4.0e-4
  disc_steps: 1
  reward_coef: 0.0
bc:
  n_bc: 1000
  weight: 10.0
print:
  w_position_per_mm: 1.0   # ∂ (Eq. 25), per mm
  w_orientation_per_deg: 1.0  # ε, per degree
  w_completion: 0.1        # η, on the remaining fraction 1 − C
  horizon: 32
  corr_rad_per_m: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
  min_step_m: 0.001
  max_error_mm: 20.0
  max_error_deg: 10.0
  start_noise_rad: 2.0e-4
  p_start_at_rest: 0.1
expert:
  augment_copies: 4
  augment_noise_rad: 3.0e-4
train:
  n_envs: 2
  env_threads: 1
  torch_threads: 1
  checkpoint_every: 100
