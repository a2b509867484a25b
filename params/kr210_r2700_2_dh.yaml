# The paper's Denavit-Hartenberg form (Eq. 7-8) of the KR210 R2700-2, a second description
# of the same robot as urdf/kr210_r2700_2_uv.urdf; a test checks both agree to 1e-9 m.
# Standard DH, each row: T = Rz(theta) Tz(d) Tx(a) Rx(alpha), theta = q + theta_offset.
# DH frame 0 has z along A1 (pointing down, so that KUKA-positive A1 is positive about z0).
base_from_dh0: { xyz_m: [0.0, 0.0, 0.0], rpy_rad: [3.141592653589793, 0.0, 0.0] }
rows:
  - { joint: joint_1, a_m: 0.330, alpha_rad:  1.5707963267948966, d_m: -0.645, theta_offset_rad:  0.0 }
  - { joint: joint_2, a_m: 1.150, alpha_rad:  0.0,                d_m:  0.0,   theta_offset_rad:  0.0 }
  - { joint: joint_3, a_m: 0.115, alpha_rad:  1.5707963267948966, d_m:  0.0,   theta_offset_rad: -1.5707963267948966 }
  - { joint: joint_4, a_m: 0.0,   alpha_rad: -1.5707963267948966, d_m: -1.220, theta_offset_rad:  0.0 }
  - { joint: joint_5, a_m: 0.0,   alpha_rad:  1.5707963267948966, d_m:  0.0,   theta_offset_rad:  0.0 }
  - { joint: joint_6, a_m: 0.0,   alpha_rad:  0.0,                d_m: -0.215, theta_offset_rad:  0.0 }
# The last DH frame sits at the flange face with link_6's orientation; tool0 is turned by pi about y.
dh6_from_tool0: { xyz_m: [0.0, 0.0, 0.0], rpy_rad: [0.0, 3.141592653589793, 0.0] }
