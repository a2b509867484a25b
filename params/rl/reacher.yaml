# Reacher recipe (paper §5.3): 600 episodes × 50 steps. Keys: uv_rl::params::RlParams;
# every key optional, unknown keys are errors.
sac:
  hidden: [256, 256]
  lr_actor: 4.0e-4        # paper §5.1
  lr_critic: 4.0e-4
  lr_alpha: 4.0e-4
  gamma: 0.98
  tau: 0.005
  batch_size: 256         # the paper's "replay buffer 256", read as the mini-batch
  buffer_size: 100000
  learning_starts: 1000
  train_every: 1
  gradient_steps: 1
  init_alpha: 0.2
gail:
  n_gail: 300             # N_GAIL episodes with the imitation term (Eq. 26-27)
  lr_disc: 4.0e-4
  disc_steps: 1
  reward_coef: 0.1        # adversarial reward, recomputed per batch (never stored)
her:
  k_future: 4
bc:
  n_bc: 300
  weight: 10.0
reacher:
  start_deg: [0.0, -90.0, 90.0, 0.0, 90.0, 0.0]
  episode_steps: 50
  tolerance_m: 0.05
  hold_steps: 5
expert:
  reacher_demos: 100      # quintic joint-space experts
train:
  n_envs: 1
  env_threads: 1
  torch_threads: 1
  checkpoint_every: 100
