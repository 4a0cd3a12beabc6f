<?xml version="1.0"?>
<!-- Written by touchfit from the arm model `Barrett WAM 7-DOF (wam7w)`.
     Frames: link k is DH frame k-1 turned by q_k; DH frame k is link k+1 at q_k+1 = 0;
     DH frame 7 (the tool plate) is `tool_plate`. Collision and visual shapes are the
     simulator's: a capsule per link written as a cylinder and two spheres, radii (m)
     0.0 0.0 0.05 0.05 0.045 0.04 0.045. <limit effort> is the arm's torque limit; the experiments' PID
     saturation is 10.0 15.0 5.0 5.0 1.0 2.0 1.0 N m. Home (rad): 0.0 -1.9 0.0 3.14 0.0 0.0 0.0. -->
<robot name="Barrett WAM 7-DOF (wam7w)" version="1.2">
  <link name="base"/>
  <joint name="joint1" type="revolute">
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <parent link="base"/>
    <child link="link1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="25.0"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="-0.00443 -0.0006599999999999925 -0.12189" rpy="-1.5707963267948966 0.0 0.0"/>
      <mass value="10.7677"/>
      <inertia ixx="1e300" ixy="-0.00213041" ixz="-0.00012485" iyy="0.11328369" iyz="0.00068555" izz="0.0904633"/>
    </inertial>
  </link>
  <joint name="joint2" type="revolute">
    <origin xyz="0.0 0.0 0.0" rpy="-1.5707963267948966 0.0 0.0"/>
    <parent link="link1"/>
    <child link="link2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0" upper="2.0" effort="20.0"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="-0.00237 -0.015419999999999998 0.03106" rpy="1.5707963267948966 0.0 0.0"/>
      <mass value="3.8749"/>
      <inertia ixx="0.02140958" ixy="0.00027172" ixz="2.461e-5" iyy="0.01377875" iyz="-0.0018192" izz="0.01558906"/>
    </inertial>
  </link>
  <joint name="joint3" type="revolute">
    <origin xyz="0.0 0.0 0.0" rpy="1.5707963267948966 0.0 0.0"/>
    <parent link="link2"/>
    <child link="link3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8" upper="2.8" effort="15.0"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0.006739999999999996 3.0000000000012706e-5 0.34249000000000007" rpy="-1.5707963267948966 0.0 0.0"/>
      <mass value="1.8023"/>
      <inertia ixx="0.05911077" ixy="-0.00249612" ixz="7.38e-6" iyy="0.0032455" iyz="-1.767e-5" izz="0.05927043"/>
    </inertial>
    <collision name="link3_capsule_cylinder">
      <origin xyz="0.0225 0.0 0.275" rpy="0.0 0.08163634212906998 0.0"/>
      <geometry><cylinder radius="0.05" length="0.551837838499681"/></geometry>
    </collision>
    <visual name="link3_capsule_cylinder">
      <origin xyz="0.0225 0.0 0.275" rpy="0.0 0.08163634212906998 0.0"/>
      <geometry><cylinder radius="0.05" length="0.551837838499681"/></geometry>
    </visual>
    <collision name="link3_capsule_start">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
    <visual name="link3_capsule_start">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </visual>
    <collision name="link3_capsule_end">
      <origin xyz="0.045 0.0 0.55" rpy="0.0 0.0 0.0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
    <visual name="link3_capsule_end">
      <origin xyz="0.045 0.0 0.55" rpy="0.0 0.0 0.0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </visual>
  </link>
  <joint name="joint4" type="revolute">
    <origin xyz="0.045 0.0 0.55" rpy="-1.5707963267948966 0.0 0.0"/>
    <parent link="link3"/>
    <child link="link4"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.9" upper="3.1" effort="15.0"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="-0.03946592 -0.11927695 6.82200000000073e-5" rpy="1.5707963267948966 0.0 0.0"/>
      <mass value="2.17266212"/>
      <inertia ixx="0.01067491" ixy="4.503e-5" ixz="-0.00135557" iyy="0.01058659" iyz="-0.00011002" izz="0.00282036"/>
    </inertial>
    <collision name="link4_capsule_cylinder">
      <origin xyz="-0.0225 0.0 0.0" rpy="0.0 1.5707963267948966 -3.141592653589793"/>
      <geometry><cylinder radius="0.05" length="0.045"/></geometry>
    </collision>
    <visual name="link4_capsule_cylinder">
      <origin xyz="-0.0225 0.0 0.0" rpy="0.0 1.5707963267948966 -3.141592653589793"/>
      <geometry><cylinder radius="0.05" length="0.045"/></geometry>
    </visual>
    <collision name="link4_capsule_start">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
    <visual name="link4_capsule_start">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </visual>
    <collision name="link4_capsule_end">
      <origin xyz="-0.045 -0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
    <visual name="link4_capsule_end">
      <origin xyz="-0.045 -0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </visual>
  </link>
  <joint name="joint5" type="revolute">
    <origin xyz="-0.045 -0.0 0.0" rpy="1.5707963267948966 0.0 0.0"/>
    <parent link="link4"/>
    <child link="link5"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.8" upper="1.3" effort="5.0"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="link5">
    <inertial>
      <origin xyz="5.483e-5 0.0014849300000000017 0.27113714" rpy="-1.5707963267948966 0.0 0.0"/>
      <mass value="0.35655692"/>
      <inertia ixx="0.00037112" ixy="-8e-8" ixz="-3e-8" iyy="0.00019434" iyz="-1.613e-5" izz="0.00038209"/>
    </inertial>
    <collision name="link5_capsule_cylinder">
      <origin xyz="0.0 0.0 0.15" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.045" length="0.3"/></geometry>
    </collision>
    <visual name="link5_capsule_cylinder">
      <origin xyz="0.0 0.0 0.15" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.045" length="0.3"/></geometry>
    </visual>
    <collision name="link5_capsule_start">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><sphere radius="0.045"/></geometry>
    </collision>
    <visual name="link5_capsule_start">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><sphere radius="0.045"/></geometry>
    </visual>
    <collision name="link5_capsule_end">
      <origin xyz="0.0 0.0 0.3" rpy="0.0 0.0 0.0"/>
      <geometry><sphere radius="0.045"/></geometry>
    </collision>
    <visual name="link5_capsule_end">
      <origin xyz="0.0 0.0 0.3" rpy="0.0 0.0 0.0"/>
      <geometry><sphere radius="0.045"/></geometry>
    </visual>
  </link>
  <joint name="joint6" type="revolute">
    <origin xyz="0.0 0.0 0.3" rpy="-1.5707963267948966 0.0 0.0"/>
    <parent link="link5"/>
    <child link="link6"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.6" upper="1.6" effort="5.0"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="link6">
    <inertial>
      <origin xyz="-5.923e-5 -0.02419052 -0.01686123" rpy="1.5707963267948966 0.0 0.0"/>
      <mass value="0.40915886"/>
      <inertia ixx="0.00054889" ixy="1.9e-7" ixz="-1e-7" iyy="0.00023846" iyz="-4.43e-5" izz="0.00045133"/>
    </inertial>
    <collision name="link6_ball">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><sphere radius="0.04"/></geometry>
    </collision>
    <visual name="link6_ball">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><sphere radius="0.04"/></geometry>
    </visual>
  </link>
  <joint name="joint7" type="revolute">
    <origin xyz="0.0 0.0 0.0" rpy="1.5707963267948966 0.0 0.0"/>
    <parent link="link6"/>
    <child link="link7"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.2" upper="2.2" effort="5.0"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="link7">
    <inertial>
      <origin xyz="0.00014836 -0.00335185 0.05992748" rpy="0.0 0.0 0.0"/>
      <mass value="0.0754827"/>
      <inertia ixx="3.911e-5" ixy="1.1634144591899855e-23" ixz="-1.9e-7" iyy="7.614e-5" iyz="2.288252544206829e-21" izz="3.877e-5"/>
    </inertial>
    <collision name="link7_cylinder">
      <origin xyz="0.0 0.0 0.03" rpy="0.0 3.141592653589793 0.0"/>
      <geometry><cylinder radius="0.045" length="0.06"/></geometry>
    </collision>
    <visual name="link7_cylinder">
      <origin xyz="0.0 0.0 0.03" rpy="0.0 3.141592653589793 0.0"/>
      <geometry><cylinder radius="0.045" length="0.06"/></geometry>
    </visual>
  </link>
  <joint name="tool_plate_joint" type="fixed">
    <origin xyz="0.0 0.0 0.06" rpy="0.0 0.0 0.0"/>
    <parent link="link7"/>
    <child link="tool_plate"/>
  </joint>
  <link name="tool_plate"/>
</robot>
