# Stage 1: every training part. A DAgger round every 2,000 env steps rolls the actor over a
# whole part (horizon 8000 covers the longest, door_panel at 11,425 points, most of the way);
# the whole-path evaluation runs on the four selection cases every 4,000 env steps.
dagger:
  every_env_steps: 2000
  horizon: 8000
  max_pairs: 80000
train:
  eval_every_env_steps: 4000
