<!--
  Franka Emika Panda (FER) with the Franka Hand, authored for qpservo from the
  published joint table (franka_description, cross-checked with franka_ros and
  MuJoCo Menagerie). Kinematics are exact; geometry is simple primitives.

  Frames: body poses follow the URDF joint origins (child = parent * Trans * RPY);
  link8 (flange, 0.107 m) is merged into `hand`, which carries the -45 deg mount.
  Sites:
    tcp              fingertip centre (hand_tcp, 0.1034 m from the flange)
    fingertip_left   centre of the left finger's marker (clear of the pad's outer face,
                     so the pad never cuts its silhouette)
    fingertip_right  centre of the right finger's marker
  The markers are bright yellow spheres on black fingers, like the paper's taped
  fingertips; the midpoint of the two marker centres lies on the TCP axis, 0.25 mm
  beyond it (pad centre at hand z 0.10365 vs the published TCP 0.1034). Joint velocity and acceleration limits live in panda.toml.

  Actuators: position servos (Menagerie gains) the sim drives with an integrated
  velocity reference, and one gripper servo on the finger tendon (metres of
  half-opening, 0 = closed, 0.04 = open).
-->
<mujoco model="panda">
  <compiler angle="radian" autolimits="true" balanceinertia="true"/>
  <option integrator="implicitfast"/>

  <default>
    <default class="panda">
      <joint armature="0.1" damping="1" axis="0 0 1"/>
      <position forcerange="-87 87"/>
      <default class="link">
        <geom type="capsule" rgba="0.82 0.83 0.85 1" contype="1" conaffinity="1" group="2"/>
      </default>
      <default class="hand">
        <geom rgba="0.12 0.12 0.13 1" contype="1" conaffinity="1" group="2"/>
      </default>
      <default class="finger">
        <joint type="slide" axis="0 1 0" range="0 0.04" armature="0.01" damping="2"/>
        <geom type="box" rgba="0.05 0.05 0.05 1" contype="1" conaffinity="1" group="2"
              friction="1.5 0.05 0.001" solref="0.004 1" solimp="0.95 0.99 0.001" condim="4"/>
      </default>
      <default class="marker">
        <geom type="sphere" size="0.009" rgba="1 0.92 0 1" contype="0" conaffinity="0"
              group="1" material="marker"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="marker" rgba="1 0.92 0 1" emission="0.7" specular="0" shininess="0"/>
  </asset>

  <worldbody>
    <body name="link0" childclass="panda">
      <inertial pos="-0.0172 0.0004 0.0745" mass="2.3966"
                fullinertia="0.009 0.0115 0.0085 0 0.002 0"/>
      <geom class="link" type="cylinder" size="0.075 0.05" pos="-0.03 0 0.05"/>
      <geom class="link" fromto="0 0 0.1 0 0 0.2" size="0.065"/>
      <body name="link1" pos="0 0 0.333" gravcomp="1">
        <inertial pos="0.00033 -0.02204 -0.04762" mass="2.7907"
                  fullinertia="0.01564782655 0.01439883526 0.00500443991 5.31236e-06 -3.676721e-05 -0.00248480843"/>
        <joint name="joint1" range="-2.8973 2.8973"/>
        <geom class="link" fromto="0 0 -0.13 0 0 -0.03" size="0.065"/>
        <geom class="link" fromto="0 0 -0.03 0 -0.06 0" size="0.06"/>
        <body name="link2" quat="0.707106781 -0.707106781 0 0" gravcomp="1">
          <inertial pos="0.00038 -0.09211 0.01908" mass="2.542"
                    fullinertia="0.01662427728 0.00462501261 0.01545124526 3.086077e-05 8.3594e-06 0.0035589983"/>
          <joint name="joint2" range="-1.7628 1.7628"/>
          <geom class="link" fromto="0 0 -0.06 0 0 0.06" size="0.06"/>
          <geom class="link" fromto="0 0 0 0 -0.2 0" size="0.06"/>
          <body name="link3" pos="0 -0.316 0" quat="0.707106781 0.707106781 0 0" gravcomp="1">
            <inertial pos="0.05152 0.01696 -0.02971" mass="2.2513"
                      fullinertia="0.00631741992 0.00866285493 0.00657804051 0.00097309955 0.00292525834 0.00093469224"/>
            <joint name="joint3" range="-2.8973 2.8973"/>
            <geom class="link" fromto="0 0 -0.12 0 0 -0.02" size="0.06"/>
            <geom class="link" fromto="0 0 -0.02 0.0825 0 -0.02" size="0.055"/>
            <body name="link4" pos="0.0825 0 0" quat="0.707106781 0.707106781 0 0" gravcomp="1">
              <inertial pos="-0.05113 0.05825 0.01698" mass="2.2037"
                        fullinertia="0.00784585566 0.00649543136 0.01003079917 -0.00339591957 0.00158704074 -0.00181477884"/>
              <joint name="joint4" range="-3.0718 -0.0698"/>
              <geom class="link" fromto="0 0 -0.05 0 0 0.05" size="0.055"/>
              <geom class="link" fromto="0 0 0.02 -0.0825 0.1 0.02" size="0.055"/>
              <body name="link5" pos="-0.0825 0.384 0" quat="0.707106781 -0.707106781 0 0" gravcomp="1">
                <inertial pos="-5e-05 0.0373 -0.0928" mass="2.2855"
                          fullinertia="0.02297014781 0.02095060919 0.00430606551 -9.49345e-06 -2.063156e-05 0.00382345782"/>
                <joint name="joint5" range="-2.8973 2.8973"/>
                <geom class="link" fromto="0 0 -0.26 0 0 -0.1" size="0.05"/>
                <geom class="link" fromto="0 0.08 -0.14 0 0.08 -0.02" size="0.04"/>
                <geom class="link" fromto="0 0 -0.05 0 0 0.04" size="0.055"/>
                <body name="link6" quat="0.707106781 0.707106781 0 0" gravcomp="1">
                  <inertial pos="0.06572 -0.00371 0.00153" mass="1.353"
                            fullinertia="0.00087964522 0.00277796968 0.00286701969 -0.00021487814 -0.00011911662 1.274322e-05"/>
                  <joint name="joint6" range="-0.0175 3.7525"/>
                  <geom class="link" fromto="0 0 -0.04 0 0 0.02" size="0.05"/>
                  <geom class="link" fromto="0 0 0 0.088 0 0" size="0.045"/>
                  <body name="link7" pos="0.088 0 0" quat="0.707106781 0.707106781 0 0" gravcomp="1">
                    <inertial pos="0.00089 -0.00044 0.05491" mass="0.35973"
                              fullinertia="0.00019541063 0.00019210361 0.00017936256 1.65231e-06 1.48826e-06 -1.31132e-06"/>
                    <joint name="joint7" range="-2.8973 2.8973"/>
                    <geom class="link" fromto="0 0 -0.02 0 0 0.09" size="0.045" rgba="0.3 0.3 0.32 1"/>
                    <body name="hand" pos="0 0 0.107" quat="0.9238795 0 0 -0.3826834" gravcomp="1">
                      <inertial pos="-3.76e-05 0.0119128 0.020726" mass="0.6544"
                                fullinertia="0.00186 0.0003 0.00174 0 0 -2e-05"/>
                      <geom class="hand" type="cylinder" size="0.04 0.01" pos="0 0 0.01"/>
                      <geom class="hand" type="box" size="0.022 0.1 0.025" pos="0 0 0.034"/>
                      <site name="tcp" pos="0 0 0.1034" size="0.004" rgba="1 0 0 1" group="4"/>
                      <body name="left_finger" pos="0 0 0.0584" gravcomp="1">
                        <inertial pos="0 0.015285 0.0219675" mass="0.0291"
                                  fullinertia="8.49e-06 8.53e-06 1.77e-06 0 0 -1.06e-06"/>
                        <joint name="finger_joint1" class="finger"/>
                        <geom class="finger" size="0.011 0.0075 0.01" pos="0 0.0185 0.011"/>
                        <geom class="finger" size="0.00875 0.0035 0.01175" pos="0 0.0159 0.02835"
                              euler="0.5236 0 0"/>
                        <geom name="left_pad" class="finger" size="0.00875 0.0076 0.00925"
                              pos="0 0.0076 0.04525" rgba="0.2 0.2 0.2 1"/>
                        <geom class="marker" pos="0 0.0255 0.04525"/>
                        <site name="fingertip_left" pos="0 0.0255 0.04525" size="0.002" group="4"/>
                      </body>
                      <body name="right_finger" pos="0 0 0.0584" quat="0 0 0 1" gravcomp="1">
                        <inertial pos="0 0.015285 0.0219675" mass="0.0291"
                                  fullinertia="8.49e-06 8.53e-06 1.77e-06 0 0 -1.06e-06"/>
                        <joint name="finger_joint2" class="finger"/>
                        <geom class="finger" size="0.011 0.0075 0.01" pos="0 0.0185 0.011"/>
                        <geom class="finger" size="0.00875 0.0035 0.01175" pos="0 0.0159 0.02835"
                              euler="0.5236 0 0"/>
                        <geom name="right_pad" class="finger" size="0.00875 0.0076 0.00925"
                              pos="0 0.0076 0.04525" rgba="0.2 0.2 0.2 1"/>
                        <geom class="marker" pos="0 0.0255 0.04525"/>
                        <site name="fingertip_right" pos="0 0.0255 0.04525" size="0.002" group="4"/>
                      </body>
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

  <tendon>
    <fixed name="split">
      <joint joint="finger_joint1" coef="0.5"/>
      <joint joint="finger_joint2" coef="0.5"/>
    </fixed>
  </tendon>

  <equality>
    <joint joint1="finger_joint1" joint2="finger_joint2" solimp="0.95 0.99 0.001" solref="0.005 1"/>
  </equality>

  <contact>
    <exclude body1="link0" body2="link1"/>
    <exclude body1="link5" body2="link7"/>
    <exclude body1="hand" body2="left_finger"/>
    <exclude body1="hand" body2="right_finger"/>
    <exclude body1="left_finger" body2="right_finger"/>
  </contact>

  <actuator>
    <position class="panda" name="actuator1" joint="joint1" kp="4500" kv="450" ctrlrange="-2.8973 2.8973"/>
    <position class="panda" name="actuator2" joint="joint2" kp="4500" kv="450" ctrlrange="-1.7628 1.7628"/>
    <position class="panda" name="actuator3" joint="joint3" kp="3500" kv="350" ctrlrange="-2.8973 2.8973"/>
    <position class="panda" name="actuator4" joint="joint4" kp="3500" kv="350" ctrlrange="-3.0718 -0.0698"/>
    <position class="panda" name="actuator5" joint="joint5" kp="2000" kv="200" ctrlrange="-2.8973 2.8973" forcerange="-12 12"/>
    <position class="panda" name="actuator6" joint="joint6" kp="2000" kv="200" ctrlrange="-0.0175 3.7525" forcerange="-12 12"/>
    <position class="panda" name="actuator7" joint="joint7" kp="2000" kv="200" ctrlrange="-2.8973 2.8973" forcerange="-12 12"/>
    <position name="gripper" tendon="split" kp="2000" kv="40" ctrlrange="0 0.04" forcerange="-140 140"/>
  </actuator>

  <keyframe>
    <key name="home" qpos="0 -0.3 0 -2.2 0 1.9 0.785 0.04 0.04"
         ctrl="0 -0.3 0 -2.2 0 1.9 0.785 0.04"/>
  </keyframe>
</mujoco>
