<?xml version="1.0"?>
<!-- gaitsweep default robot: a planar, human-sized biped (about 48 kg) with six pitch
     joints and flat feet. Leg segment lengths follow Unitree H1 (0.40 m thigh and shank).
     The sagittal plane is x (forward) - z (up); every joint rotates about +y, so a positive
     hip angle swings the leg backwards and the knee bends in [0, 2.4] rad.
     Each foot's sole is the bottom face of its collision box: 0.08 m below the ankle, from
     0.07 m behind to 0.15 m ahead of it. -->
<robot name="biped6">
  <link name="pelvis">
    <inertial>
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <mass value="30.0"/>
      <inertia ixx="1.1" ixy="0" ixz="0" iyy="1.2" iyz="0" izz="0.35"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <geometry><box size="0.20 0.30 0.55"/></geometry>
    </visual>
  </link>

  <joint name="left_hip" type="revolute">
    <parent link="pelvis"/><child link="left_thigh"/>
    <origin xyz="0 0.09 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="200" velocity="8"/>
  </joint>
  <link name="left_thigh">
    <inertial>
      <origin xyz="0 0 -0.17" rpy="0 0 0"/>
      <mass value="5.0"/>
      <inertia ixx="0.095" ixy="0" ixz="0" iyy="0.095" iyz="0" izz="0.01"/>
    </inertial>
    <visual><origin xyz="0 0 -0.2"/><geometry><cylinder radius="0.05" length="0.4"/></geometry></visual>
  </link>
  <joint name="left_knee" type="revolute">
    <parent link="left_thigh"/><child link="left_shank"/>
    <origin xyz="0 0 -0.40" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="2.4" effort="250" velocity="8"/>
  </joint>
  <link name="left_shank">
    <inertial>
      <origin xyz="0 0 -0.17" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.035" ixy="0" ixz="0" iyy="0.035" iyz="0" izz="0.005"/>
    </inertial>
    <visual><origin xyz="0 0 -0.2"/><geometry><cylinder radius="0.04" length="0.4"/></geometry></visual>
  </link>
  <joint name="left_ankle" type="revolute">
    <parent link="left_shank"/><child link="left_foot"/>
    <origin xyz="0 0 -0.40" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.0" upper="1.0" effort="120" velocity="8"/>
  </joint>
  <link name="left_foot">
    <inertial>
      <origin xyz="0.03 0 -0.04" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.005"/>
    </inertial>
    <visual><origin xyz="0.04 0 -0.06"/><geometry><box size="0.22 0.10 0.04"/></geometry></visual>
    <collision><origin xyz="0.04 0 -0.06"/><geometry><box size="0.22 0.10 0.04"/></geometry></collision>
  </link>

  <joint name="right_hip" type="revolute">
    <parent link="pelvis"/><child link="right_thigh"/>
    <origin xyz="0 -0.09 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="200" velocity="8"/>
  </joint>
  <link name="right_thigh">
    <inertial>
      <origin xyz="0 0 -0.17" rpy="0 0 0"/>
      <mass value="5.0"/>
      <inertia ixx="0.095" ixy="0" ixz="0" iyy="0.095" iyz="0" izz="0.01"/>
    </inertial>
    <visual><origin xyz="0 0 -0.2"/><geometry><cylinder radius="0.05" length="0.4"/></geometry></visual>
  </link>
  <joint name="right_knee" type="revolute">
    <parent link="right_thigh"/><child link="right_shank"/>
    <origin xyz="0 0 -0.40" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="2.4" effort="250" velocity="8"/>
  </joint>
  <link name="right_shank">
    <inertial>
      <origin xyz="0 0 -0.17" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.035" ixy="0" ixz="0" iyy="0.035" iyz="0" izz="0.005"/>
    </inertial>
    <visual><origin xyz="0 0 -0.2"/><geometry><cylinder radius="0.04" length="0.4"/></geometry></visual>
  </link>
  <joint name="right_ankle" type="revolute">
    <parent link="right_shank"/><child link="right_foot"/>
    <origin xyz="0 0 -0.40" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.0" upper="1.0" effort="120" velocity="8"/>
  </joint>
  <link name="right_foot">
    <inertial>
      <origin xyz="0.03 0 -0.04" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.005"/>
    </inertial>
    <visual><origin xyz="0.04 0 -0.06"/><geometry><box size="0.22 0.10 0.04"/></geometry></visual>
    <collision><origin xyz="0.04 0 -0.06"/><geometry><box size="0.22 0.10 0.04"/></geometry></collision>
  </link>
</robot>
