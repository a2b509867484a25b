# Stage 2: half the learning rates and windows placed over turns more often, from stage 1's
# best checkpoint (on the selection parts).
sac:
  lr_actor: 0.0002
  lr_critic: 0.0002
print:
  p_start_in_turns: 0.5
dagger:
  every_env_steps: 2000
  horizon: 8000
  max_pairs: 80000
train:
  eval_every_env_steps: 4000
