<?xml version="1.0"?>
<!--
  The two-link rotary arm of Chen et al. (2014), Section 4, Fig. 2, with the "actual" parameters
  printed there: point masses at the link ends, r1 = 0.287 m, m1 = 6.83 kg, r2 = 0.2005 m,
  m2 = 3.09 kg.

  Geometry: the arm moves in the vertical x-z plane of base_link; gravity is along -z (the
  project's default gravity vector). Both joints turn about -y, so that q = 0 points the link
  along +x (horizontal) and a positive angle raises it: q1 is measured from the horizontal and
  q2 relative to link 1, which is the reading under which the paper's (20) has
  G1 = (m1 + m2) r1 cos q1 + m2 r2 cos(q1 + q2) (the printed "cos q2" in G1 is a slip).

  Point masses: each <inertial> has the link's mass at the link end and zero rotational inertia
  about it (positive semi-definite, and the triangle inequality holds with equality).

  Limits (chosen, the paper gives none):
  - position +-3.14 rad: the paper's trajectory stays within +-0.75 rad; the margin only catches
    runaways.
  - velocity 4 rad/s: the desired speeds peak near 1.1 rad/s (joint 1) and 0.9 rad/s (joint 2).
  - effort 250 N m (joint 1) and 150 N m (joint 2): the paper's friction alone is up to
    80 + 10 |dq| N m per joint, gravity up to 34 N m (joint 1) and 6.1 N m (joint 2), the payload
    disturbance 10 N m, plus the inertial and feedback terms; the limits leave room for the
    computed-torque transient of Case 1 while still bounding a runaway.
-->
<robot name="two_link_paper">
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
      <mass value="6.83"/>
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
      <mass value="3.09"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
</robot>
