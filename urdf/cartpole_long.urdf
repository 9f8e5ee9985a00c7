<?xml version="1.0"?>
<!-- Cartpole for improper_ros: the paper's table (l = 1 m).
     Cart 1.0 kg on a frictionless prismatic joint along +x, pole 0.1 kg, a uniform
     box of length 2 m (half-length l = 1 m) hinged about +y, so positive
     theta tilts the tip towards +x. Inertias are exact for the boxes; load with
     URDF_USE_INERTIA_FROM_FILE so pybullet does not recompute them. -->
<robot name="cartpole">
  <link name="slideBar">
    <visual>
      <geometry><box size="30 0.05 0.05"/></geometry>
      <material name="green"><color rgba="0 0.8 0.8 1"/></material>
    </visual>
    <inertial>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <link name="cart">
    <visual>
      <geometry><box size="0.5 0.5 0.2"/></geometry>
      <material name="blue"><color rgba="0 0 0.8 1"/></material>
    </visual>
    <inertial>
      <mass value="1.0"/>
      <inertia ixx="0.024166667" ixy="0" ixz="0" iyy="0.024166667" iyz="0" izz="0.041666667"/>
    </inertial>
  </link>
  <joint name="slider_to_cart" type="prismatic">
    <axis xyz="1 0 0"/>
    <origin xyz="0 0 0"/>
    <parent link="slideBar"/>
    <child link="cart"/>
    <limit effort="1000.0" lower="-15" upper="15" velocity="100"/>
  </joint>
  <link name="pole">
    <visual>
      <geometry><box size="0.05 0.05 2"/></geometry>
      <origin rpy="0 0 0" xyz="0 0 1"/>
      <material name="white"><color rgba="1 1 1 1"/></material>
    </visual>
    <inertial>
      <origin xyz="0 0 1"/>
      <mass value="0.1"/>
      <inertia ixx="0.033354167" ixy="0" ixz="0" iyy="0.033354167" iyz="0" izz="4.1666667e-05"/>
    </inertial>
  </link>
  <joint name="cart_to_pole" type="continuous">
    <axis xyz="0 1 0"/>
    <origin xyz="0 0 0"/>
    <parent link="cart"/>
    <child link="pole"/>
  </joint>
</robot>
