# A GAIL-SAC policy for parts it has never seen (issue 21): `uv_print train --experiment
# experiments/general_gail_sac/` runs it (and goes on after an interruption) and ships
# policies/general_gail_sac/. The cmd_experiment module docs say what each key means.
# Its state is run/seed<S>/ (committed at each stop, so that a new checkout goes on; run/experts/
# is planned again); a seed whose run directory is missing but whose policy shipped is restored
# from policies/general_gail_sac/.
#
# Parts (each whole part, at both placements, in one set only):
# - train: the parts the policy learns on (demonstrations, episodes, DAgger rollouts);
# - select: the policy of each stage, and the seed that ships, are chosen on these alone
#   (base.yaml's train.select: the geometric mean over these cases of each one's maximum
#   position error over all its points);
# - test: in nothing but the final report. helmet_cap's expert itself has open issues
#   (issue 17: wrist singularity), far_plate's other placement is out of reach.
name: general_gail_sac
algo: gail-sac
seeds: [1, 2, 3]
recipe: base.yaml
# warm start: the whole windshield agent (its actor learned the arm's Jacobian near the
# windshield; its three centroid inputs now read 0)
from: policies/windshield_gail_sac.safetensors
parts:
  train: [windshield, windshield@other, flat_plate, flat_plate@other, cylinder_patch,
          cylinder_patch@other, dome, dome@other, door_panel, door_panel@other, saddle,
          saddle@other]
  select: [long_strip, long_strip@other, dome_spiral, dome_spiral@other]
  test: [half_pipe, half_pipe@other, far_plate, helmet_cap, helmet_cap@other]
stages:
  - name: corpus
    overlay: corpus.yaml
    episodes: 6000
  - name: polish
    overlay: polish.yaml
    episodes: 1500
