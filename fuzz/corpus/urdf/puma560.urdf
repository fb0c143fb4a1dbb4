<?xml version="1.0"?>
<!--
  Unimation PUMA 560, rigid-body dynamics of Armstrong, Khatib and Burdick (1986) as tabulated in
  Peter Corke's Robotics Toolbox (robotics-toolbox-python, roboticstoolbox/models/DH/Puma560.py;
  P. Corke and B. Armstrong-Helouvry, "A search for consensus among model parameters reported for
  the PUMA 560 robot", ICRA 1994), standard Denavit-Hartenberg parameters (a, d, alpha):
    1: (0, 0.672, pi/2)   2: (0.4318, 0, 0)   3: (0.0203, 0.15005, -pi/2)
    4: (0, 0.4318, pi/2)  5: (0, 0, -pi/2)    6: (0, 0, 0)
  masses 0, 17.4, 4.8, 0.82, 0.34, 0.09 kg; centres of mass r_i and principal inertias
  [Ixx Iyy Izz] about the centre of mass in DH frame i as in that table; joint ranges from the
  same file (Wang & Chen 1991).

  Conversion to URDF: link i's frame is DH frame i-1 turned by q_i about its z axis, so joint i
  has origin xyz = (a_{i-1}, 0, d_{i-1}), rpy = (alpha_{i-1}, 0, 0) and axis z; link i's
  <inertial> is DH frame i expressed in that frame: xyz = (a_i, 0, d_i) + Rx(alpha_i) r_i,
  rpy = (alpha_i, 0, 0), inertia = the tabulated principal inertias.

  Departures from the table:
  - link 1: the table gives m = 0 and I = [0, 0.35, 0] (only the moment about the joint-1 axis,
    DH y1, is identified). URDF needs a positive mass and a physical inertia, so link 1 has
    m = 0.001 kg on the joint-1 axis and Ixx = Izz = 0.175 kg m^2 (triangle inequality met with
    equality); link 1 only ever turns about that axis, so neither changes D, C or G.
  - link 3: the tabulated I = [0.066, 0.086, 0.0125] is not a physical inertia (Ixx + Izz =
    0.0785 < Iyy = 0.086 violates the triangle inequality, which ctracc refuses); Izz is raised to
    0.020 kg m^2, the smallest value that makes it physical. This one does change the dynamics
    (by at most 0.0075 kg m^2 in D), and is the only such change.
  - the armature (rotor) inertias Jm G^2 and the friction of the table are not rigid-body data
    and are not in this file.
  Limits (chosen, not published): velocity 2 rad/s (joints 1-3) and 4 rad/s (joints 4-6);
  effort 100, 200, 100, 30, 30, 30 N m, round values well above the largest gravity torques
  over the joint ranges (about 46 N m at joint 2 and 9 N m at joint 3).
  Check: `ctracc model --urdf puma560.urdf --q 0,0,0,0,0,0` gives g = (0, 37.4837, 0.2489, 0, 0, 0)
  N m, the toolbox's gravload at its zero pose qz.
-->
<robot name="puma560">
  <link name="base_link"/>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.792526803190927" upper="2.792526803190927" velocity="2.0" effort="100"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0 0 0.672" rpy="1.5707963267948966 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="0.175" ixy="0" ixz="0" iyy="0.35" iyz="0" izz="0.175"/>
    </inertial>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.672" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7853981633974483" upper="3.9269908169872414" velocity="2.0" effort="200"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.068 0.006 0.2275" rpy="0 0 0"/>
      <mass value="17.4"/>
      <inertia ixx="0.13" ixy="0" ixz="0" iyy="0.524" iyz="0" izz="0.539"/>
    </inertial>
  </link>
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.4318 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.9269908169872414" upper="0.7853981633974483" velocity="2.0" effort="100"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0 0.07 0.16415" rpy="-1.5707963267948966 0 0"/>
      <mass value="4.8"/>
      <inertia ixx="0.066" ixy="0" ixz="0" iyy="0.086" iyz="0" izz="0.02"/>
    </inertial>
  </link>
  <joint name="joint4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0.0203 0 0.15005" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.9198621771937625" upper="2.9670597283903604" velocity="4.0" effort="30"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0 0 0.4508" rpy="1.5707963267948966 0 0"/>
      <mass value="0.82"/>
      <inertia ixx="0.0018" ixy="0" ixz="0" iyy="0.0013" iyz="0" izz="0.0018"/>
    </inertial>
  </link>
  <joint name="joint5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 0 0.4318" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7453292519943295" upper="1.7453292519943295" velocity="4.0" effort="30"/>
  </joint>
  <link name="link5">
    <inertial>
      <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
      <mass value="0.34"/>
      <inertia ixx="0.0003" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0003"/>
    </inertial>
  </link>
  <joint name="joint6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.6425758103" upper="4.6425758103" velocity="4.0" effort="30"/>
  </joint>
  <link name="link6">
    <inertial>
      <origin xyz="0 0 0.032" rpy="0 0 0"/>
      <mass value="0.09"/>
      <inertia ixx="0.00015" ixy="0" ixz="0" iyy="0.00015" iyz="0" izz="4e-05"/>
    </inertial>
  </link>
  <joint name="tool_flange" type="fixed">
    <parent link="link6"/>
    <child link="tool0"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tool0"/>
</robot>
