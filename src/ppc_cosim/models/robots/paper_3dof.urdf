<?xml version="1.0"?>
<!-- The 3-DoF RRR manipulator of Vo, Truong, Kang (Sensors 2022), Table 1,
     with the joint conventions of docs/paper-model.md section 1.
     Base frame: z up. Joint 1 yaws about base z; joints 2 and 3 pitch.
     Link 2 and 3 frames: x along the link, y along the joint axis; the
     joint-2 frame is rolled by pi so that positive q2 raises link 2. -->
<robot name="paper_3dof">
  <link name="base_link"/>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1416" upper="3.1416" effort="500" velocity="5"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0 0 -0.7461" rpy="0 0 0"/>
      <mass value="33.429"/>
      <inertia ixx="0.7486" ixy="0" ixz="0" iyy="0.5518" iyz="0" izz="0.5570"/>
    </inertial>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.25" rpy="3.141592653589793 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.1416" upper="3.1416" effort="500" velocity="5"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.3477 0 0" rpy="0 0 0"/>
      <mass value="34.129"/>
      <inertia ixx="0.3080" ixy="0" ixz="0" iyy="2.4655" iyz="0" izz="2.3938"/>
    </inertial>
  </link>

  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.7 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.1416" upper="3.1416" effort="500" velocity="5"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0.3142 0 0" rpy="0 0 0"/>
      <mass value="15.612"/>
      <inertia ixx="0.0446" ixy="0" ixz="0" iyy="0.7092" iyz="0" izz="0.7207"/>
    </inertial>
  </link>

  <joint name="ee_joint" type="fixed">
    <parent link="link3"/>
    <child link="ee"/>
    <origin xyz="0.6 0 0" rpy="0 0 0"/>
  </joint>
  <link name="ee"/>
</robot>
