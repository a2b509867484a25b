# RSI streaming parameters: `uv_print stream --params` reads this file, and the kuka_bridge
# node takes the same keys, with the same defaults and checks, as ROS 2 parameters
# (params/cell.yaml). This file holds the defaults. Joint limits are not here: they come
# from the robot model (urdf/ + params/robot.yaml).
cycle_s: 0.004               # IPO_FAST 4 ms (0.012 for IPO)
speed_factor: 1.0            # share of the joint speed limits a commanded step may use
accel_factor: 1.0            # share of the acceleration limits (stop ramp, trajectory check)
correction_range_deg: [90.0, 90.0, 90.0, 90.0, 90.0, 90.0]   # RSI AK range of the standard config
start_tolerance_deg: 0.5     # first trajectory point vs the robot's pose
settle_cycles: 25            # uv_print stream: cycles held at the last point before exiting
allow_approach: false        # true: approach a far first point with a slow explicit move
approach_speed_factor: 0.1   # share of the speed limits the approach uses
approach_accel_factor: 0.25  # share of the acceleration limits the approach uses
check_accel: true            # refuse trajectories that accelerate harder than allowed, as streamed
max_consecutive_malformed: 5 # malformed robot frames in a row before a moving stream ramps down
robot_address: ""            # the robot: "IP" or "IP:PORT"; "" = the first sender, latched
robot_timeout_cycles: 125    # no packet for this many cycles: the robot's RSI context is gone
max_points: 1000000          # trajectories with more points are refused (56 bytes a point)
max_duration_s: 3600.0       # trajectories (with their approach) lasting longer are refused
on_new_trajectory: refuse    # while one streams: refuse | replace_after_stop
rt_priority: 0               # SCHED_FIFO priority of the RSI thread (1-99); 0 = leave as is
rt_cpu: -1                   # pin the RSI thread to this CPU (an isolated core); -1 = no pinning
