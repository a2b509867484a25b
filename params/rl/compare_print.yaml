# The printing recipe of the algorithm comparison (scripts/compare_rl.sh; paper Table 3 and
# Fig. 9, issue 21 item 5): SAC, BC-SAC, GAIL-SAC and HER-SAC all train with this file alone,
# from scratch, on the windshield, three seeds each, 3,000 episodes. It is stage 1 of the
# shipped windshield GAIL-SAC (params/rl/windshield_gail_sac.yaml: the settings were chosen for
# GAIL-SAC, and the comparison says so) plus `her` (the Reacher recipe's k = 4) and a
# whole-path evaluation every 10,000 env steps, so that each run's deployed policy is also
# measured over the whole part (OUT/eval.csv; no run is selected on it: the comparison reports
# each run's last evaluation). Keys: uv_rl::params::RlParams.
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
her:
  k_future: 4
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
  eval_every_env_steps: 10000
