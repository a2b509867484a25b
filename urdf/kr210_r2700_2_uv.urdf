<?xml version="1.0"?>
<!--
  KUKA KR210 R2700-2 with a UV inkjet print head (Toshiba F3 class), for uv_print.

  Written for this project from published figures (KUKA data sheet R2700-2):
    d1 0.645 m, a1 0.330 m, a2 1.150 m, a3 0.115 m, d4 1.220 m, flange 0.215 m.
  Joint conventions are KUKA-native (the values a KUKA pendant shows for A1..A6):
  every joint rotates about its local z axis; the joint origins orient those axes so that
  positive angles turn the same way as on the controller (A1 positive turns clockwise seen
  from above, A2 = -90 deg puts the upper arm vertical, A2 = A3 = 0 stretches the arm
  horizontally along +x of base_link).
  Frames follow the ROS 2 KUKA descriptions:
    base_link  robot base (KUKA ROBROOT), z up
    flange     ROS-Industrial flange: x out of the mounting face
    tool0      all-zeros tool frame: z out of the mounting face (KUKA $TOOL = 0)
    print_head print head body, bolted to tool0
    tcp        centre of the nozzle plate; z along the jetting direction (into the part),
               x across the nozzle row = along the feed.  Its transform from tool0 is a
               default here; the runtime value comes from params/print_head.yaml.
  Velocity limits: 116.8/111.4/112/179/172/220 deg/s. Position limits:
  A1 +-185, A2 -140..-5, A3 -120..168, A4 +-350, A5 +-125, A6 +-350 deg.
  Acceleration limits are not part of URDF: see params/kr210_r2700_2_limits.yaml.
-->
<robot name="kr210_r2700_2_uv">
  <link name="base_link">
    <visual>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <geometry><cylinder radius="0.45" length="0.4"/></geometry>
    </visual>
  </link>
  <link name="link_1"/>
  <link name="link_2"/>
  <link name="link_3"/>
  <link name="link_4"/>
  <link name="link_5"/>
  <link name="link_6"/>

  <joint name="joint_1" type="revolute">
    <parent link="base_link"/>
    <child link="link_1"/>
    <origin xyz="0 0 0" rpy="3.141592653589793 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.2288591161895095" upper="3.2288591161895095" velocity="2.038544566329" effort="7290"/>
  </joint>
  <joint name="joint_2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0.330 0 -0.645" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.443460952792061" upper="-0.08726646259971647" velocity="1.944296786722" effort="8910"/>
  </joint>
  <joint name="joint_3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="1.150 0 0" rpy="0 0 -1.5707963267948966"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="2.9321531433504737" velocity="1.954768762234" effort="6988.85"/>
  </joint>
  <joint name="joint_4" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="0.115 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.1086523819801535" upper="6.1086523819801535" velocity="3.124139361070" effort="2274.29"/>
  </joint>
  <joint name="joint_5" type="revolute">
    <parent link="link_4"/>
    <child link="link_5"/>
    <origin xyz="0 0 -1.220" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.181661564992912" upper="2.181661564992912" velocity="3.001966313430" effort="1398.30"/>
  </joint>
  <joint name="joint_6" type="revolute">
    <parent link="link_5"/>
    <child link="link_6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.1086523819801535" upper="6.1086523819801535" velocity="3.839724354388" effort="781.55"/>
  </joint>

  <!-- ROS-Industrial 'base' frame: KUKA ROBROOT -->
  <link name="base"/>
  <joint name="base_link-base" type="fixed">
    <parent link="base_link"/>
    <child link="base"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <!-- ROS-Industrial 'flange' frame: x out of the flange face -->
  <link name="flange"/>
  <joint name="link_6-flange" type="fixed">
    <parent link="link_6"/>
    <child link="flange"/>
    <origin xyz="0 0 -0.215" rpy="0 1.5707963267948966 0"/>
  </joint>
  <!-- ROS-Industrial 'tool0' frame: z out of the flange face -->
  <link name="tool0"/>
  <joint name="link_6-tool0" type="fixed">
    <parent link="link_6"/>
    <child link="tool0"/>
    <origin xyz="0 0 -0.215" rpy="0 3.141592653589793 0"/>
  </joint>

  <!-- UV print head: a 120 x 80 x 140 mm body bolted to the flange, nozzle plate 150 mm out. -->
  <link name="print_head">
    <visual>
      <origin xyz="0 0 0.075" rpy="0 0 0"/>
      <geometry><box size="0.120 0.080 0.140"/></geometry>
    </visual>
    <inertial>
      <origin xyz="0 0 0.075" rpy="0 0 0"/>
      <mass value="6.5"/>
      <inertia ixx="0.0141" ixy="0" ixz="0" iyy="0.0184" iyz="0" izz="0.0113"/>
    </inertial>
  </link>
  <joint name="tool0-print_head" type="fixed">
    <parent link="tool0"/>
    <child link="print_head"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tcp"/>
  <joint name="print_head-tcp" type="fixed">
    <parent link="print_head"/>
    <child link="tcp"/>
    <origin xyz="0 0 0.150" rpy="0 0 0"/>
  </joint>
</robot>
