<!--
  Zebra ZERO (Integrated Motions Inc.), 6-DOF arm with a wrist force/torque sensor.

  Kinematics after thesis Appendix A.1: J1 normal to the base, J2 orthogonal to and
  intersecting J1, J3 parallel to J2, a spherical wrist (J4, J5, J6 intersecting at the wrist
  centre) in the plane of the arm. Zero pose: upper arm vertical, forearm horizontal along +x.
  Lengths, limits and masses: see README.md in this folder (sources and estimates).
  The peg, the gripper fingers' contact geoms and the platform are added by replica.zebra.scene.
-->
<mujoco model="zebra_zero">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="zebra">
      <joint damping="0.05" armature="0.03"/>
      <geom contype="0" conaffinity="0" group="1" rgba="0.85 0.85 0.82 1"/>
      <position kp="4000" kv="40" forcerange="-40 40"/>
      <default class="wrist">
        <joint armature="0.004" damping="0.01"/>
        <position kp="600" kv="4" forcerange="-6 6"/>
      </default>
      <default class="dark">
        <geom rgba="0.15 0.15 0.15 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="base" childclass="zebra">
      <geom name="base_plate" type="box" size="0.09 0.09 0.006" pos="0 0 0.006" class="dark"/>
      <body name="link1" pos="0 0 0.012" gravcomp="1">
        <joint name="j1" axis="0 0 1" range="-3.1416 3.1416"/>
        <inertial pos="0 0 0.09" mass="2.5" diaginertia="0.012 0.012 0.008"/>
        <geom name="carriage" type="cylinder" size="0.06 0.09" pos="0 0 0.09"/>
        <geom name="tower_l" type="box" size="0.035 0.012 0.05" pos="0 0.05 0.19" class="dark"/>
        <geom name="tower_r" type="box" size="0.035 0.012 0.05" pos="0 -0.05 0.19" class="dark"/>
        <body name="link2" pos="0 0 0.228" gravcomp="1">
          <joint name="j2" axis="0 1 0" range="-0.5236 3.4907"/>
          <inertial pos="0 0 0.12" mass="1.6" diaginertia="0.016 0.016 0.002"/>
          <geom name="upper_arm" type="capsule" fromto="0 0 0 0 0 0.30" size="0.03"/>
          <body name="link3" pos="0 0 0.30" gravcomp="1">
            <joint name="j3" axis="0 1 0" range="-2.4 1.4"/>
            <inertial pos="0.08 0 0" mass="1.0" diaginertia="0.001 0.006 0.006"/>
            <geom name="forearm" type="capsule" fromto="0 0 0 0.19 0 0" size="0.024"/>
            <body name="link4" pos="0.19 0 0" gravcomp="1">
              <joint name="j4" axis="1 0 0" range="-3.1416 3.1416" class="wrist"/>
              <inertial pos="0.02 0 0" mass="0.25" diaginertia="0.0002 0.0002 0.0002"/>
              <geom name="wrist_tube" type="cylinder" fromto="0 0 0 0.04 0 0" size="0.02" class="dark"/>
              <body name="link5" pos="0.0475 0 0" gravcomp="1">
                <joint name="j5" axis="0 1 0" range="-2.2 2.2" class="wrist"/>
                <inertial pos="0.01 0 0" mass="0.15" diaginertia="0.0001 0.0001 0.0001"/>
                <geom name="wrist_ball" type="sphere" size="0.02"/>
                <body name="link6" pos="0 0 0" gravcomp="1">
                  <joint name="j6" axis="1 0 0" range="-3.1416 3.1416" class="wrist"/>
                  <inertial pos="0.03 0 0" mass="0.08" diaginertia="0.00004 0.00004 0.00004"/>
                  <geom name="flange" type="cylinder" fromto="0.02 0 0 0.04 0 0" size="0.022" class="dark"/>
                  <site name="wrist_center" pos="0 0 0" size="0.004"/>
                  <!-- Tool coordinates: z along J6, out of the flange. gravcomp stands for the
                       controller's compensation of the tool's weight: the sensor still
                       reads it (the flange carries it), the servos do not sag under it. -->
                  <body name="ft_sensor" pos="0.04 0 0" quat="0.70710678 0 0.70710678 0" gravcomp="1">
                    <inertial pos="0 0 0.015" mass="0.12" diaginertia="0.00003 0.00003 0.00004"/>
                    <geom name="ft_body" type="cylinder" size="0.03 0.015" pos="0 0 0.015" rgba="0.55 0.6 0.65 1"/>
                    <site name="ft_site" pos="0 0 0" size="0.005"/>
                    <body name="gripper" pos="0 0 0.03" gravcomp="1">
                      <inertial pos="0 0 0.035" mass="0.30" diaginertia="0.0003 0.0003 0.0002"/>
                      <geom name="palm" type="box" size="0.045 0.022 0.012" pos="0 0 0.012" class="dark"/>
                      <!-- the fingers, the peg and the tool site are added by replica.zebra.scene -->
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="m1" joint="j1" class="zebra"/>
    <position name="m2" joint="j2" class="zebra"/>
    <position name="m3" joint="j3" class="zebra"/>
    <position name="m4" joint="j4" class="wrist"/>
    <position name="m5" joint="j5" class="wrist"/>
    <position name="m6" joint="j6" class="wrist"/>
  </actuator>

  <sensor>
    <force name="ft_force" site="ft_site"/>
    <torque name="ft_torque" site="ft_site"/>
  </sensor>
</mujoco>
