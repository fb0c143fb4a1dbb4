<?xml version="1.0"?>
<!--
  A kinematic cycle that urdfdom accepts: base_link is the only link without a parent joint (so
  urdfdom finds its one root), while links A and B are each the child of the other. Before the
  loader checked the tree, `ctracc model --base A` spun forever, `--tip A` grew memory without
  bound and `ctraccd --check-config` with robot.base_link: A hung. Must be refused.
-->
<robot name="kinematic_cycle">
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
  <joint name="a_to_b" type="revolute">
    <parent link="A"/>
    <child link="B"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/>
  </joint>
  <joint name="b_to_a" type="revolute">
    <parent link="B"/>
    <child link="A"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/>
  </joint>
</robot>
