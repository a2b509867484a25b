# Planner parameters for `uv_print plan` (and the planner node). Units in the key names.
common:
  print_speed_mm_s: 200.0      # TCP speed held on print swaths
  link_speed_mm_s: 500.0       # TCP speed cap on retract / return / approach moves
  link_rotation_speed_deg_s: 45.0  # head turning rate on link moves (B/C repositions)
  seed_joints_deg: [0.0, -90.0, 90.0, 0.0, 45.0, 0.0]   # first IK solution is chosen near this
  joint_weights: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]         # |Δq| weights for nearest-solution choice
optimal:
  rotation_tolerance_deg: 2.0  # free rotation of the head about its own axis
  rotation_samples: 5
  rotation_weight: 0.5
  rotation_change_weight: 5.0
  singularity_weight: 2.0
  velocity_factor: 0.9         # share of the joint speed limits used
  acceleration_factor: 0.9     # share of the joint acceleration limits used
  speed_hold_tolerance: 0.005
  position_tolerance_mm: 0.02  # half a 600 dpi dot
  orientation_tolerance_deg: 0.05
  link_orientation_smoothing_mm: 0.0  # half-width (mm along the path) of a head-orientation smoothing on link moves, TCP positions exact; 0 = off (30: windshield 100.0 -> 92.8 s, links up to 0.52° from the reference, the saddle 3 % slower)
  tangential_acceleration_share: 1.0  # share of the joint acceleration limits the speed-up / slow-down along the path may use (1 = all; the profile bounds the bridge's own cubic, so no headroom is needed since session 13)
  uniform_print_speed: false   # each swath at the requested speed or the most its joints allow (the limit named); true: one speed for the whole job (a head fired at a fixed frequency)
fitness:                       # Eq. 28 weights (see crates/uv_planning/src/metaheuristic.rs)
  w_cartesian: 1.0
  w_joint_smooth: 100000.0
  w_cartesian_smooth: 1.0
  lambda: 100.0
  control_points: 12
  max_correction_deg: 1.0
ga:                            # budget: 32 × 60 = 1,952 fitness evaluations
  seed: 1
  population: 32
  generations: 60
  tournament: 3
  crossover_rate: 0.9
  mutation_rate: 0.05
  mutation_sigma: 0.1
  elites: 2
pso:                           # budget: 32 × 61 = 1,952 fitness evaluations
  seed: 1
  particles: 32
  iterations: 60
  inertia: 0.72
  cognitive: 1.49
  social: 1.49
plan:                          # checks every plan gets (learned ones included) before it is written
  max_error_mm: 1.0            # a point whose TCP (FK of the plan) is farther from its reference point is an issue
  min_print_speed_mm_s: 20.0   # a swath that can only be printed slower is an issue (a crawling plan is no plan)
