<!-- A small hand-written quadruped for the importer's tests (quadruped-gui; public domain).
     Degrees (MJCF's default angle unit), eulerseq zyx, nested default classes, childclass,
     a freejoint, rotated inertials (quat, euler, fullinertia), a calf body turned by euler with
     its knee axis reversed, a hip flexion axis reversed (RF), motors with a gear, two keyframes.
     tests/data/toy_quadruped.urdf is the same robot in URDF. -->
<mujoco model="toy_quadruped">
  <compiler eulerseq="zyx" autolimits="true"/>
  <default>
    <geom contype="0"/>
    <motor gear="2"/>
    <default class="leg">
      <joint damping="0.1"/>
      <motor ctrlrange="-20 20"/>
      <default class="haa"><joint axis="1 0 0" range="-45 45"/></default>
      <default class="hfe"><joint axis="0 1 0" range="-90 120"/></default>
      <default class="kfe"><joint axis="0 1 0" range="-160 -20"/><motor ctrlrange="-30 30"/></default>
      <default class="kfe_hind"><joint axis="0 1 0" range="20 160"/><motor ctrlrange="-30 30"/></default>
    </default>
  </default>
  <asset><mesh name="hip" file="meshes/hip.stl"/></asset>
  <worldbody>
    <geom name="floor" type="plane" size="5 5 0.1"/>
    <body name="base" pos="0 0 0.4">
      <freejoint name="root"/>
      <inertial pos="0.01 0 0.02" euler="10 0 0" mass="8" fullinertia="0.1 0.3 0.35 0.001 0.002 0"/>
      <body name="LF_hip" pos="0.25 0.1 0" childclass="leg">
        <inertial pos="0 0.03 0" mass="0.5" diaginertia="0.001 0.0012 0.0009"/>
        <joint name="LF_HAA" class="haa"/>
        <geom type="mesh" mesh="hip"/>
        <body name="LF_thigh" pos="0 0.06 0">
          <inertial pos="0 0 -0.1" quat="0.9961947 0 0.0871557 0" mass="1.0" diaginertia="0.004 0.0042 0.0005"/>
          <joint name="LF_HFE" class="hfe" axis="0 1 0"/>
          <body name="LF_calf" pos="0 0 -0.22" euler="180 0 0">
            <inertial pos="0 0 -0.1" mass="0.3" fullinertia="0.002 0.002 0.0001 0 0.0001 0"/>
            <joint name="LF_KFE" class="kfe" axis="0 -1 0"/>
            <site name="LF_foot" pos="0 0 -0.22"/>
            <geom name="LF_sole" type="sphere" size="0.02" pos="0 0 -0.22" mass="0"/>
          </body>
        </body>
      </body>
      <body name="LH_hip" pos="-0.25 0.1 0" childclass="leg">
        <inertial pos="0 0.03 0" mass="0.5" diaginertia="0.001 0.0012 0.0009"/>
        <joint name="LH_HAA" class="haa"/>
        <geom type="mesh" mesh="hip"/>
        <body name="LH_thigh" pos="0 0.06 0">
          <inertial pos="0 0 -0.1" quat="0.9961947 0 0.0871557 0" mass="1.0" diaginertia="0.004 0.0042 0.0005"/>
          <joint name="LH_HFE" class="hfe" axis="0 1 0"/>
          <body name="LH_calf" pos="0 0 -0.22">
            <inertial pos="0 0 -0.1" mass="0.3" fullinertia="0.002 0.002 0.0001 0 0.0001 0"/>
            <joint name="LH_KFE" class="kfe_hind"/>
            <site name="LH_foot" pos="0 0 -0.22"/>
            <geom name="LH_sole" type="sphere" size="0.02" pos="0 0 -0.22" mass="0"/>
          </body>
        </body>
      </body>
      <body name="RF_hip" pos="0.25 -0.1 0" childclass="leg">
        <inertial pos="0 -0.03 0" mass="0.5" diaginertia="0.001 0.0012 0.0009"/>
        <joint name="RF_HAA" class="haa"/>
        <geom type="mesh" mesh="hip"/>
        <body name="RF_thigh" pos="0 -0.06 0">
          <inertial pos="0 0 -0.1" quat="0.9961947 0 0.0871557 0" mass="1.0" diaginertia="0.004 0.0042 0.0005"/>
          <joint name="RF_HFE" class="hfe" axis="0 -1 0"/>
          <body name="RF_calf" pos="0 0 -0.22">
            <inertial pos="0 0 -0.1" mass="0.3" fullinertia="0.002 0.002 0.0001 0 0.0001 0"/>
            <joint name="RF_KFE" class="kfe"/>
            <site name="RF_foot" pos="0 0 -0.22"/>
            <geom name="RF_sole" type="sphere" size="0.02" pos="0 0 -0.22" mass="0"/>
          </body>
        </body>
      </body>
      <body name="RH_hip" pos="-0.25 -0.1 0" childclass="leg">
        <inertial pos="0 -0.03 0" mass="0.5" diaginertia="0.001 0.0012 0.0009"/>
        <joint name="RH_HAA" class="haa"/>
        <geom type="mesh" mesh="hip"/>
        <body name="RH_thigh" pos="0 -0.06 0">
          <inertial pos="0 0 -0.1" quat="0.9961947 0 0.0871557 0" mass="1.0" diaginertia="0.004 0.0042 0.0005"/>
          <joint name="RH_HFE" class="hfe" axis="0 1 0"/>
          <body name="RH_calf" pos="0 0 -0.22">
            <inertial pos="0 0 -0.1" mass="0.3" fullinertia="0.002 0.002 0.0001 0 0.0001 0"/>
            <joint name="RH_KFE" class="kfe_hind"/>
            <site name="RH_foot" pos="0 0 -0.22"/>
            <geom name="RH_sole" type="sphere" size="0.02" pos="0 0 -0.22" mass="0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="LF_HAA" joint="LF_HAA" class="haa"/>
    <motor name="LF_HFE" joint="LF_HFE" class="hfe"/>
    <motor name="LF_KFE" joint="LF_KFE" class="kfe"/>
    <motor name="LH_HAA" joint="LH_HAA" class="haa"/>
    <motor name="LH_HFE" joint="LH_HFE" class="hfe"/>
    <motor name="LH_KFE" joint="LH_KFE" class="kfe_hind"/>
    <motor name="RF_HAA" joint="RF_HAA" class="haa"/>
    <motor name="RF_HFE" joint="RF_HFE" class="hfe"/>
    <motor name="RF_KFE" joint="RF_KFE" class="kfe"/>
    <motor name="RH_HAA" joint="RH_HAA" class="haa"/>
    <motor name="RH_HFE" joint="RH_HFE" class="hfe"/>
    <motor name="RH_KFE" joint="RH_KFE" class="kfe_hind"/>
  </actuator>
  <keyframe>
    <key name="crouch" qpos="0 0 0.3 1 0 0 0 0.0 1.0 -2.0 0.0 -1.0 2.0 0.0 -1.0 -2.0 0.0 -1.0 2.0"/>
    <key name="stand" qpos="0 0 0.4 1 0 0 0 0.05 0.6 -1.2 0.05 -0.6 1.2 -0.05 -0.6 -1.2 -0.05 -0.6 1.2"/>
  </keyframe>
</mujoco>
