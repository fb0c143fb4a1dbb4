<?xml version="1.0"?>
<!--
  The controller's NOMINAL model of the paper's two-link arm (Chen et al. 2014, Section 4): the
  same geometry and limits as two_link_paper.urdf (the "actual" robot), with both link masses
  20 % lower than the actual ones: m1 = 0.8 x 6.83 = 5.464 kg, m2 = 0.8 x 3.09 = 2.472 kg.
  This mass error is the structured uncertainty (D^ != D, H^ != H) of the project's paper
  scenario; the paper does not give its nominal parameters numerically.
-->
<robot name="two_link_paper_nominal">
  <link name="base_link"/>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.14" upper="3.14" velocity="4.0" effort="250.0"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0.287 0 0" rpy="0 0 0"/>
      <mass value="5.464"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.287 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.14" upper="3.14" velocity="4.0" effort="150.0"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0.2005 0 0" rpy="0 0 0"/>
      <mass value="2.472"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
</robot>
