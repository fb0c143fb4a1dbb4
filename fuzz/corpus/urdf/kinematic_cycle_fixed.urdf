<?xml version="1.0"?>
<!--
  The fixed-joint variant of kinematic_cycle.urdf: base_link is urdfdom's one root, links A and
  B are each the child of the other through fixed joints. Before the loader checked the tree,
  `ctracc model --base A` crashed (unbounded recursion through the fixed joints). Must be refused.
-->
<robot name="kinematic_cycle_fixed">
  <link name="base_link"/>
  <link name="A">
    <inertial>
      <mass value="1"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
  </link>
  <link name="B">
    <inertial>
      <mass value="1"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
  </link>
  <joint name="a_to_b" type="fixed">
    <parent link="A"/>
    <child link="B"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="b_to_a" type="fixed">
    <parent link="B"/>
    <child link="A"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
  </joint>
</robot>
