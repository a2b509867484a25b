# RSI streaming parameters of `uv_print stream` (the kuka_bridge node has its own ROS 2
# parameter file). Joint limits are not here: they come from the robot model
# (urdf/ + params/robot.yaml).
cycle_s: 0.004               # IPO_FAST 4 ms (0.012 for IPO)
speed_factor: 1.0            # share of the joint speed limits a commanded step may use
accel_factor: 1.0            # share of the acceleration limits (stop ramp, trajectory check)
correction_range_deg: [90.0, 90.0, 90.0, 90.0, 90.0, 90.0]   # RSI AK range of the standard config
start_tolerance_deg: 0.5     # first trajectory point vs the robot's pose
settle_cycles: 25            # cycles held at the last point before exiting
allow_approach: false        # true: approach a far first point with a slow explicit move
