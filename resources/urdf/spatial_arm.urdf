<?xml version="1.0"?>
<!-- spatial_arm.json as URDF: a 400 kg servicing satellite (a 1.2 x 1.2 x 1.4 m box of uniform
     density) and a 6-DoF arm with axes z-y-y-z-y-z on the centre of its top face; the links
     are solid cylinders. Read by resources/scenarios/spatial_arm_urdf.json. -->
<robot name="spatial_arm">
  <link name="satellite">
    <inertial><origin xyz="0 0 0"/><mass value="400.0"/><inertia ixx="113.3" iyy="113.3" izz="96.0" ixy="0.0" ixz="0.0" iyz="0.0"/></inertial>
  </link>
  <link name="shoulder_column">
    <inertial><origin xyz="0 0 0.1"/><mass value="4.0"/><inertia ixx="0.01693" iyy="0.01693" izz="0.0072" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="shoulder_yaw" type="revolute">
    <parent link="satellite"/><child link="shoulder_column"/>
    <origin xyz="0 0 0.7" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="50" velocity="1.0"/>
  </joint>
  <link name="upper_arm">
    <inertial><origin xyz="0 0 0.45"/><mass value="8.0"/><inertia ixx="0.545" iyy="0.545" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="shoulder_pitch" type="revolute">
    <parent link="shoulder_column"/><child link="upper_arm"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3.14" upper="3.14" effort="50" velocity="1.0"/>
  </joint>
  <link name="forearm">
    <inertial><origin xyz="0 0 0.4"/><mass value="6.0"/><inertia ixx="0.323" iyy="0.323" izz="0.006075" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="elbow_pitch" type="revolute">
    <parent link="upper_arm"/><child link="forearm"/>
    <origin xyz="0 0 0.9" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3.14" upper="3.14" effort="30" velocity="1.0"/>
  </joint>
  <link name="wrist_1">
    <inertial><origin xyz="0 0 0.05"/><mass value="2.0"/><inertia ixx="0.002467" iyy="0.002467" izz="0.0016" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="wrist_yaw" type="revolute">
    <parent link="forearm"/><child link="wrist_1"/>
    <origin xyz="0 0 0.8" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="10" velocity="1.0"/>
  </joint>
  <link name="wrist_2">
    <inertial><origin xyz="0 0 0.05"/><mass value="1.5"/><inertia ixx="0.00185" iyy="0.00185" izz="0.0012" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="wrist_pitch" type="revolute">
    <parent link="wrist_1"/><child link="wrist_2"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3.14" upper="3.14" effort="10" velocity="1.0"/>
  </joint>
  <link name="wrist_3">
    <inertial><origin xyz="0 0 0.06"/><mass value="1.5"/><inertia ixx="0.003" iyy="0.003" izz="0.0015" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="wrist_roll" type="revolute">
    <parent link="wrist_2"/><child link="wrist_3"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="5" velocity="1.0"/>
  </joint>
</robot>
