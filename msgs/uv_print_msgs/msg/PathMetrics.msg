# Path accuracy and smoothness of a joint trajectory against the reference path, as the
# evaluator (uv_metrics::Metrics) defines them. Positions in base_link. A value that is not
# defined for this trajectory (no print intervals, no acceleration limits) is NaN.

std_msgs/Header header

# Planner method that produced the trajectory when known ("" otherwise).
string method

# Accuracy over the compared (trajectory sample, reference point) pairs.
float64 max_position_error_mm        # max |p_i - p_i^ref| (paper Eq. 29)
float64 rms_position_error_mm        # sqrt(mean |p_i - p_i^ref|^2)
float64 max_path_deviation_mm        # max distance to the reference polyline (Eq. 11)
float64 mean_path_deviation_mm
float64[3] mse_mm2                   # mean squared error per plane xz, xy, yz (Table 4), mm^2
float64[3] max_error_mm              # max error per plane xz, xy, yz (Fig. 11)
float64 max_orientation_error_deg    # geodesic angle of R_ref^T R
float64 mean_orientation_error_deg
float64 max_orientation_error_eq12_deg
float64 completion                   # C at the last compared point (Eq. 13-15)
float64 ac_mean                      # mean AC_t (Eq. 16)
float64 ac_max                       # max AC_t (Eq. 16)

# Smoothness and speed over every sample.
float64 joint_smoothness             # Eq. 30, rad^2
float64[6] joint_velocity_std        # rad/s, A1..A6
float64[6] joint_velocity_change_std # rad/s, A1..A6
float64[3] cartesian_velocity_variation_std  # x, y, z, mm/s^2
float64 tcp_speed_cv                 # coefficient of variation of the TCP print speed
float64 tcp_print_speed_mean_mm_s

# Feasibility against the KR210's limits.
uint32 joint_limit_violations        # (sample, joint) pairs outside the position limits
float64 max_joint_speed_ratio        # max |v| / v_max
float64 max_joint_accel_ratio        # max |a| / a_max
float64[6] joint_speed_ratio
float64[6] joint_accel_ratio

# Sizes.
float64 path_length_mm
float64 reference_length_mm
float64 duration_s
uint32 trajectory_samples
uint32 reference_points
uint32 compared_points

# Added: max position error over the print points only (swaths without lead-ins, lead-outs
# and links), mm; NaN without print points.
float64 max_print_position_error_mm
