# Robot model used by every uv_print stage (import, planners, evaluator, RL, nodes).
# Paths are relative to this file.
urdf: ../urdf/kr210_r2700_2_uv.urdf
# The print head TCP. `tcp` is a frame of the URDF; this transform from tool0 replaces the
# default written there, so a re-measured head only changes this file.
# Default head: nozzle plate 150 mm out along tool0 z, TCP axes parallel to tool0
# (z = jetting direction into the part, x = feed direction across the nozzle row).
tool:
  frame: tcp
  parent_frame: tool0
  xyz_m: [0.0, 0.0, 0.150]
  rpy_rad: [0.0, 0.0, 0.0]
# Published KR210 R2700-2 axis accelerations (not part of URDF), rad/s^2.
acceleration_limits_rad_s2:
  joint_1: 1.98271
  joint_2: 1.26288
  joint_3: 2.56508
  joint_4: 7.03857
  joint_5: 1.76397
  joint_6: 1.87268
