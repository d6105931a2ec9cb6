<?xml version="1.0"?>
<robot name="cart_pendulum">
  <link name="world" />
  <link name="cart">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0 0 0" />
      <mass value="1.0" />
      <inertia ixx="0.0" ixy="0" ixz="0" iyy="0.0" iyz="0" izz="0.0" />
    </inertial>
  </link>
  <joint name="cart" type="prismatic">
    <parent link="world" />
    <child link="cart" />
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0" />
    <axis xyz="1.0 0.0 0.0" />
    <limit lower="-1e6" upper="1e6" effort="1e6" velocity="1e6" />
  </joint>
  <link name="pendulum_link">
    <inertial>
      <origin xyz="0.0 0.0 1.0" rpy="0 0 0" />
      <mass value="1.0" />
      <inertia ixx="0.0" ixy="0" ixz="0" iyy="0.0" iyz="0" izz="0.0" />
    </inertial>
  </link>
  <joint name="pendulum" type="revolute">
    <parent link="cart" />
    <child link="pendulum_link" />
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0" />
    <axis xyz="0.0 1.0 0.0" />
    <limit lower="-1e6" upper="1e6" effort="1e6" velocity="1e6" />
  </joint>
</robot>
