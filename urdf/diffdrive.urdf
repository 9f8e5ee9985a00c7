<?xml version="1.0"?>
<!-- A two-wheel differential-drive robot for improper_ros's course-following demo.
     Chassis 12 kg (0.5 x 0.36 x 0.12 m box); two driven wheels of radius 0.1 m on
     continuous joints about +y, 0.4 m apart (track width, centre to centre), on the
     chassis' x = 0 line so the robot turns about that point; two frictionless
     caster spheres, front and rear, so the chassis never pitches onto the ground (its friction is set to zero at load). The wheels collide as spheres (one contact
     point each: a cylinder's rim contacts make pybullet veer on a straight command); their radius and
     the track width are read back from this file by envs/diffdrive.py. -->
<robot name="diffdrive">
  <link name="base_link">
    <visual>
      <origin xyz="-0.05 0 0.12"/>
      <geometry><box size="0.5 0.36 0.12"/></geometry>
      <material name="orange"><color rgba="0.9 0.5 0.1 1"/></material>
    </visual>
    <collision>
      <origin xyz="-0.05 0 0.12"/>
      <geometry><box size="0.5 0.36 0.12"/></geometry>
    </collision>
    <inertial>
      <origin xyz="-0.05 0 0.12"/>
      <mass value="12.0"/>
      <inertia ixx="0.144" ixy="0" ixz="0" iyy="0.264" iyz="0" izz="0.3796"/>
    </inertial>
  </link>
  <link name="left_wheel">
    <visual>
      <origin rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.1" length="0.04"/></geometry>
      <material name="black"><color rgba="0.1 0.1 0.1 1"/></material>
    </visual>
    <collision>
      <geometry><sphere radius="0.1"/></geometry>
    </collision>
    <inertial>
      <mass value="0.8"/>
      <inertia ixx="0.0021" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.0021"/>
    </inertial>
  </link>
  <link name="right_wheel">
    <visual>
      <origin rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.1" length="0.04"/></geometry>
      <material name="black"><color rgba="0.1 0.1 0.1 1"/></material>
    </visual>
    <collision>
      <geometry><sphere radius="0.1"/></geometry>
    </collision>
    <inertial>
      <mass value="0.8"/>
      <inertia ixx="0.0021" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.0021"/>
    </inertial>
  </link>
  <link name="rear_caster">
    <collision>
      <geometry><sphere radius="0.045"/></geometry>
    </collision>
    <visual>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>
    </visual>
    <inertial>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <link name="front_caster">
    <collision>
      <geometry><sphere radius="0.045"/></geometry>
    </collision>
    <visual>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>
    </visual>
    <inertial>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="left_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="left_wheel"/>
    <origin xyz="0 0.2 0.1"/>
    <axis xyz="0 1 0"/>
  </joint>
  <joint name="right_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="right_wheel"/>
    <origin xyz="0 -0.2 0.1"/>
    <axis xyz="0 1 0"/>
  </joint>
  <joint name="rear_caster_joint" type="fixed">
    <parent link="base_link"/>
    <child link="rear_caster"/>
    <origin xyz="-0.25 0 0.05"/>
  </joint>
  <joint name="front_caster_joint" type="fixed">
    <parent link="base_link"/>
    <child link="front_caster"/>
    <origin xyz="0.15 0 0.05"/>
  </joint>
</robot>
