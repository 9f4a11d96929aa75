<?xml version="1.0"?>
<!-- The robot of tests/data/toy_quadruped.xml in URDF (quadruped-gui's tests; public domain):
     a massless root frame with the inertia on a link fixed to it, rotated inertial origins,
     unresolvable package:// meshes, feet as fixed links with sphere collisions. -->
<robot name="toy_quadruped">
  <link name="base"/>
  <link name="trunk">
    <inertial><origin xyz="0.01 0 0.02" rpy="0 0 0.17453292519943295"/><mass value="8"/>
      <inertia ixx="0.1" iyy="0.3" izz="0.35" ixy="0.001" ixz="0.002" iyz="0"/></inertial>
  </link>
  <joint name="base_to_trunk" type="fixed"><parent link="base"/><child link="trunk"/></joint>
  <link name="LF_hip">
    <visual><geometry><mesh filename="package://toy_description/meshes/hip.dae"/></geometry></visual>
    <inertial><origin xyz="0 0.03 0"/><mass value="0.5"/><inertia ixx="0.001" iyy="0.0012" izz="0.0009" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="LF_HAA" type="revolute"><parent link="base"/><child link="LF_hip"/>
    <origin xyz="0.25 0.1 0"/><axis xyz="1 0 0"/><limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="40" velocity="20"/></joint>
  <link name="LF_thigh">
    <inertial><origin xyz="0 0 -0.1" rpy="0 0.17453292519943295 0"/><mass value="1.0"/><inertia ixx="0.004" iyy="0.0042" izz="0.0005" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="LF_HFE" type="revolute"><parent link="LF_hip"/><child link="LF_thigh"/>
    <origin xyz="0 0.06 0"/><axis xyz="0 1 0"/><limit lower="-1.5707963267948966" upper="2.0943951023931953" effort="40" velocity="20"/></joint>
  <link name="LF_calf">
    <inertial><origin xyz="0 0 -0.1"/><mass value="0.3"/><inertia ixx="0.002" iyy="0.002" izz="0.0001" ixy="0" ixz="0.0001" iyz="0"/></inertial>
  </link>
  <joint name="LF_KFE" type="revolute"><parent link="LF_thigh"/><child link="LF_calf"/>
    <origin xyz="0 0 -0.22" rpy="0 0 3.141592653589793"/><axis xyz="0 -1 0"/><limit lower="-2.792526803190927" upper="-0.3490658503988659" effort="60" velocity="20"/></joint>
  <link name="LF_foot">
    <collision><geometry><sphere radius="0.02"/></geometry></collision>
  </link>
  <joint name="LF_foot_fixed" type="fixed"><parent link="LF_calf"/><child link="LF_foot"/><origin xyz="0 0 -0.22"/></joint>
  <link name="LH_hip">
    <visual><geometry><mesh filename="package://toy_description/meshes/hip.dae"/></geometry></visual>
    <inertial><origin xyz="0 0.03 0"/><mass value="0.5"/><inertia ixx="0.001" iyy="0.0012" izz="0.0009" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="LH_HAA" type="revolute"><parent link="base"/><child link="LH_hip"/>
    <origin xyz="-0.25 0.1 0"/><axis xyz="1 0 0"/><limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="40" velocity="20"/></joint>
  <link name="LH_thigh">
    <inertial><origin xyz="0 0 -0.1" rpy="0 0.17453292519943295 0"/><mass value="1.0"/><inertia ixx="0.004" iyy="0.0042" izz="0.0005" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="LH_HFE" type="revolute"><parent link="LH_hip"/><child link="LH_thigh"/>
    <origin xyz="0 0.06 0"/><axis xyz="0 1 0"/><limit lower="-1.5707963267948966" upper="2.0943951023931953" effort="40" velocity="20"/></joint>
  <link name="LH_calf">
    <inertial><origin xyz="0 0 -0.1"/><mass value="0.3"/><inertia ixx="0.002" iyy="0.002" izz="0.0001" ixy="0" ixz="0.0001" iyz="0"/></inertial>
  </link>
  <joint name="LH_KFE" type="revolute"><parent link="LH_thigh"/><child link="LH_calf"/>
    <origin xyz="0 0 -0.22"/><axis xyz="0 1 0"/><limit lower="0.3490658503988659" upper="2.792526803190927" effort="60" velocity="20"/></joint>
  <link name="LH_foot">
    <collision><geometry><sphere radius="0.02"/></geometry></collision>
  </link>
  <joint name="LH_foot_fixed" type="fixed"><parent link="LH_calf"/><child link="LH_foot"/><origin xyz="0 0 -0.22"/></joint>
  <link name="RF_hip">
    <visual><geometry><mesh filename="package://toy_description/meshes/hip.dae"/></geometry></visual>
    <inertial><origin xyz="0 -0.03 0"/><mass value="0.5"/><inertia ixx="0.001" iyy="0.0012" izz="0.0009" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="RF_HAA" type="revolute"><parent link="base"/><child link="RF_hip"/>
    <origin xyz="0.25 -0.1 0"/><axis xyz="1 0 0"/><limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="40" velocity="20"/></joint>
  <link name="RF_thigh">
    <inertial><origin xyz="0 0 -0.1" rpy="0 0.17453292519943295 0"/><mass value="1.0"/><inertia ixx="0.004" iyy="0.0042" izz="0.0005" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="RF_HFE" type="revolute"><parent link="RF_hip"/><child link="RF_thigh"/>
    <origin xyz="0 -0.06 0"/><axis xyz="0 -1 0"/><limit lower="-1.5707963267948966" upper="2.0943951023931953" effort="40" velocity="20"/></joint>
  <link name="RF_calf">
    <inertial><origin xyz="0 0 -0.1"/><mass value="0.3"/><inertia ixx="0.002" iyy="0.002" izz="0.0001" ixy="0" ixz="0.0001" iyz="0"/></inertial>
  </link>
  <joint name="RF_KFE" type="revolute"><parent link="RF_thigh"/><child link="RF_calf"/>
    <origin xyz="0 0 -0.22"/><axis xyz="0 1 0"/><limit lower="-2.792526803190927" upper="-0.3490658503988659" effort="60" velocity="20"/></joint>
  <link name="RF_foot">
    <collision><geometry><sphere radius="0.02"/></geometry></collision>
  </link>
  <joint name="RF_foot_fixed" type="fixed"><parent link="RF_calf"/><child link="RF_foot"/><origin xyz="0 0 -0.22"/></joint>
  <link name="RH_hip">
    <visual><geometry><mesh filename="package://toy_description/meshes/hip.dae"/></geometry></visual>
    <inertial><origin xyz="0 -0.03 0"/><mass value="0.5"/><inertia ixx="0.001" iyy="0.0012" izz="0.0009" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="RH_HAA" type="revolute"><parent link="base"/><child link="RH_hip"/>
    <origin xyz="-0.25 -0.1 0"/><axis xyz="1 0 0"/><limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="40" velocity="20"/></joint>
  <link name="RH_thigh">
    <inertial><origin xyz="0 0 -0.1" rpy="0 0.17453292519943295 0"/><mass value="1.0"/><inertia ixx="0.004" iyy="0.0042" izz="0.0005" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="RH_HFE" type="revolute"><parent link="RH_hip"/><child link="RH_thigh"/>
    <origin xyz="0 -0.06 0"/><axis xyz="0 1 0"/><limit lower="-1.5707963267948966" upper="2.0943951023931953" effort="40" velocity="20"/></joint>
  <link name="RH_calf">
    <inertial><origin xyz="0 0 -0.1"/><mass value="0.3"/><inertia ixx="0.002" iyy="0.002" izz="0.0001" ixy="0" ixz="0.0001" iyz="0"/></inertial>
  </link>
  <joint name="RH_KFE" type="revolute"><parent link="RH_thigh"/><child link="RH_calf"/>
    <origin xyz="0 0 -0.22"/><axis xyz="0 1 0"/><limit lower="0.3490658503988659" upper="2.792526803190927" effort="60" velocity="20"/></joint>
  <link name="RH_foot">
    <collision><geometry><sphere radius="0.02"/></geometry></collision>
  </link>
  <joint name="RH_foot_fixed" type="fixed"><parent link="RH_calf"/><child link="RH_foot"/><origin xyz="0 0 -0.22"/></joint>
</robot>
