<!--
  Boston Dynamics Atlas v5 (DRC Finals, 7-DoF arms) with the Carnegie Robotics MultiSense SL
  head, authored for qpservo from the published kinematic table (osrf/drcsim
  atlas_v5_simple_shapes.urdf + multisense_sl_v4.urdf @ 020259c1, Apache-2.0; cross-checked with
  Drake atlas_convex_hull.urdf and IHMC atlas_unplugged_v5). Kinematics and inertials are the
  table's; geometry is the table's simple-shape collision primitives.

  Frames: body poses follow the URDF joint origins (child = parent * Trans(xyz) * RPY(rpy), written
  as `euler` with eulerseq="XYZ", i.e. fixed-axis roll-pitch-yaw exactly like URDF rpy); body
  names are the URDF link names, joint names the URDF joint names.
  - pelvis: the root, on a free joint `pelvis_free` (DRCSim spawns it at z = 0.93 m). The
    controller treats the tree from the pelvis down; the sim may drive the pelvis kinematically.
  - Left arm: the table's frames, rotated pi about z at l_arm_shz compared with the right arm
    (offsets with -y, negated axes). l_arm_wry2: the sources disagree on its sign. We use axis
    0 -1 0 in the (rotated) l_hand frame, i.e. +y of the pelvis at the zero pose, as in
    drcsim atlas_v5.urdf, IHMC and Drake (l_arm_lwy); atlas_v5_simple_shapes.urdf alone has
    axis 0 1 0 (pelvis -y). Range is symmetric, so only that joint's sign convention differs.
  - Not modelled: the Hokuyo spindle (hokuyo_joint is welded at 0, the lidar is unused) and the
    1e-5 kg sensor frame links (camera frames, LEDs); the SA cameras and IMU are sites.

  Right hand (not in the table; a simple stand-in for the Robotiq 3-finger gripper): a palm
  0.12 m out along r_hand -y (the approach axis, palm +z), thumb `r_finger_a` opposing fingers
  `r_finger_b` and `r_finger_c`, one hinge each (0 = open, 1.2 rad = closed), coupled by
  equality constraints and driven by one actuator `r_gripper` on the tendon `r_grip` (rad, the
  mean finger angle). Dark fingers; bright yellow emissive marker spheres (like the paper's
  taped fingertips) beside the knuckles of thumb A and finger C, clear of all finger and palm
  geometry on the hand's outer side, with sites at their centres:
    fingertip_a   thumb marker centre
    fingertip_c   finger C marker centre
    tcp           midpoint of the two markers with the gripper open (the grasp centre; a 7 cm
                  ball centred there is enclosed by all three fingers); the line from
                  fingertip_a to fingertip_c is the gripper's in-image orientation.

  Head: MultiSense SL stereo pair, cameras `multisense_left` / `multisense_right` on the head
  link at y = +/-0.035 (0.07 m baseline), z = -0.002, looking along head +x. Sites
  `left_camera_optical_frame` / `right_camera_optical_frame` are the optical frames (x right,
  y down, z forward; URDF rpy -pi/2 0 -pi/2, the URDF's 1.5708 taken as pi/2); a MuJoCo camera
  frame is its optical frame rotated pi about x. The real imager is 1024x544 at 80 deg HFOV; we
  render 640x340, the same aspect, so fovy = 48.052 deg still gives 80 deg HFOV with square pixels
  (fx = fy = (width / 2) / tan(40 deg) = 381.4 px). Why: mujoco.Renderer on EGL here (2 CPU
  cores, no shadows, no multisampling) takes per stereo pair about 5 ms at 640x340 and 7.6 ms at
  1024x544 for the robot alone on an idle machine, but 13 ms and 22 ms with a lit floor while
  other processes kept both cores busy. At the paper's 30 Hz the smaller image leaves room for
  physics, publishing and the controller on the same two cores, and has 2.6x fewer bytes to send
  and search. The paper used 30 Hz grayscale.

  Collisions: robot geoms have contype 2 / conaffinity 1, so they touch the world (floor, objects,
  default contype 1) but never each other. Arm, neck and hand bodies have gravcomp="1" (the IHMC
  controllers compensate arm gravity); torso and legs do not. Actuators: one position servo per
  joint (kp = 20 x effort for arms and neck, 10 x effort elsewhere, force limited to the URDF
  effort); joint velocity and acceleration limits live in atlas.toml.
-->
<mujoco model="atlas">
  <compiler angle="radian" autolimits="true" balanceinertia="true" eulerseq="XYZ"/>
  <option integrator="implicitfast"/>

  <visual>
    <quality shadowsize="0" offsamples="0"/>
    <global offwidth="1024" offheight="576"/>
  </visual>

  <default>
    <default class="atlas">
      <joint damping="0.1" armature="0.1"/>
      <geom contype="2" conaffinity="1" group="2"/>
      <default class="link">
        <geom rgba="0.78 0.79 0.81 1"/>
      </default>
      <default class="foot">
        <geom rgba="0.3 0.3 0.32 1" friction="1.5 0.005 0.0001"/>
      </default>
      <default class="head">
        <geom rgba="0.16 0.16 0.17 1"/>
      </default>
      <default class="lens">
        <geom rgba="0.02 0.02 0.04 1" contype="0" conaffinity="0"/>
      </default>
      <default class="hand">
        <geom rgba="0.12 0.12 0.13 1"/>
      </default>
      <default class="finger">
        <joint range="0 1.2" damping="0.5" armature="0.005"/>
        <geom type="capsule" size="0.007" rgba="0.05 0.05 0.05 1" friction="1.5 0.05 0.001"
              condim="4" solref="0.004 1" solimp="0.95 0.99 0.001"/>
      </default>
      <default class="marker">
        <geom type="sphere" size="0.012" rgba="1 0.92 0 1" contype="0" conaffinity="0"
              group="1" material="marker"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="marker" rgba="1 0.92 0 1" emission="0.7" specular="0" shininess="0"/>
  </asset>

  <worldbody>
    <!-- pelvis z 0.936119: foot boxes on z = 0 at the zero pose (DRCSim spawns at 0.93) -->
    <body name="pelvis" pos="0 0 0.936119" childclass="atlas">
      <freejoint name="pelvis_free"/>
      <inertial pos="0.0111 0 0.0271" mass="9.509"
                fullinertia="0.1244 0.0958 0.1167 0.0008 -0.0007 -0.0005"/>
      <geom class="link" type="cylinder" size="0.11 0.03" pos="0.046 0 0.01" euler="1.570796327 0 0"/>
      <geom class="link" type="cylinder" size="0.11 0.03" pos="-0.03 0 0.01" euler="1.570796327 0 0"/>
      <geom class="link" type="cylinder" size="0.16 0.025" pos="0.01 0.042 0.09"/>
      <geom class="link" type="cylinder" size="0.16 0.025" pos="0.01 -0.042 0.09"/>
      <geom class="link" type="box" size="0.05 0.075 0.1" pos="-0.1 0 -0.02"/>
      <body name="imu_link" pos="0.05991527603 0 -0.01415">
        <inertial pos="0 0 0" mass="0.1" diaginertia="0.001 0.001 0.001"/>
        <site name="imu" size="0.005" group="4"/>
      </body>
      <body name="ltorso" pos="-0.0125 0 0">
        <inertial pos="-0.0112984 -3.15366e-06 0.0746835" mass="2.27"
                  fullinertia="0.0039092 0.00341694 0.00174492 -5.04491e-08 -0.000342157 4.87119e-07"/>
        <joint name="back_bkz" axis="0 0 1" range="-0.663225 0.663225"/>
        <body name="mtorso" pos="0 0 0.162">
          <inertial pos="-0.00816266 -0.0131245 0.0305974" mass="0.799"
                    fullinertia="0.000454181 0.000483282 0.000444215 -6.10764e-05 3.94009e-05 5.27463e-05"/>
          <joint name="back_bky" axis="0 1 0" range="-0.219388 0.538783"/>
          <geom class="link" type="cylinder" size="0.02 0.075" pos="0 0 -0.02"/>
          <body name="utorso" pos="0 0 0.05">
            <inertial pos="-0.0622 0.0023 0.3157" mass="84.409"
                      fullinertia="1.577 1.602 0.565 -0.032 0.102 0.047"/>
            <joint name="back_bkx" axis="1 0 0" range="-0.523599 0.523599"/>
            <geom class="link" type="box" size="0.2 0.175 0.25" pos="-0.102 0 0.25"/>
            <geom class="link" type="box" size="0.065 0.25 0.05" pos="0.2 0 0.46" euler="0 1.5707 0"/>
            <geom class="link" type="box" size="0.1 0.115 0.05" pos="0.2 0 0.285" euler="0 1.7 0"/>
            <geom class="link" type="box" size="0.1 0.09 0.05" pos="0.15 0 0.1" euler="0 2 0"/>
            <geom class="link" type="box" size="0.253153 0.1708595 0.06" pos="-0.035 0 0.6265"/>
            <geom class="link" type="cylinder" size="0.008 0.065" pos="0.208 0 0.8215" euler="1.5707 0 0"/>
            <geom class="link" type="cylinder" size="0.008 0.075" pos="0.208 -0.125 0.745" euler="-0.38535 0 0"/>
            <geom class="link" type="cylinder" size="0.008 0.075" pos="0.208 0.125 0.745" euler="0.38535 0 0"/>
            <geom class="link" type="cylinder" size="0.008 0.075" pos="0.063 -0.125 0.745" euler="-0.38535 0 0"/>
            <geom class="link" type="cylinder" size="0.008 0.075" pos="0.063 0.125 0.745" euler="0.38535 0 0"/>
            <geom class="link" type="cylinder" size="0.008 0.075" pos="0.14 0.06 0.8215" euler="1.5707 0 1.5707"/>
            <geom class="link" type="cylinder" size="0.008 0.075" pos="0.14 -0.06 0.8215" euler="1.5707 0 1.5707"/>
            <geom class="link" type="box" size="0.1 0.125 0.005" pos="-0.029 0 0.731" euler="0 -0.65 0"/>
            <geom class="link" type="cylinder" size="0.008 0.065" pos="0.063 0 0.8215" euler="1.5707 0 0"/>
            <geom class="link" type="cylinder" size="0.055 0.008" pos="0.261 0.156 0.6215" euler="1.5707 0 0"/>
            <geom class="link" type="cylinder" size="0.055 0.008" pos="0.261 -0.156 0.6215" euler="1.5707 0 0"/>
            <body name="head" pos="0.2546 0 0.6215" gravcomp="1">
              <inertial pos="-0.075493 3.3383e-05 0.02774" mass="1.41984"
                        fullinertia="0.0039688 0.0041178 0.0035243 -1.5797e-06 -0.00089293 -6.8415e-07"/>
              <joint name="neck_ry" axis="0 1 0" range="-0.602139 1.14319"/>
              <geom class="head" type="box" size="0.06555 0.06 0.02955" pos="-0.0503 0 -0.00195"/>
              <geom class="head" type="box" size="0.0234 0.06 0.0592" pos="-0.093 0 0.0868"/>
              <camera name="multisense_left" pos="0 0.035 -0.002" xyaxes="0 -1 0 0 0 1" fovy="48.052" resolution="640 340"/>
              <site name="left_camera_optical_frame" pos="0 0.035 -0.002" quat="0.5 -0.5 0.5 -0.5" size="0.005" group="4"/>
              <camera name="multisense_right" pos="0 -0.035 -0.002" xyaxes="0 -1 0 0 0 1" fovy="48.052" resolution="640 340"/>
              <site name="right_camera_optical_frame" pos="0 -0.035 -0.002" quat="0.5 -0.5 0.5 -0.5" size="0.005" group="4"/>
              <site name="head_imu" pos="-0.0475 0.035 0" size="0.005" group="4"/>
              <geom class="lens" type="cylinder" size="0.012 0.004" pos="0.0062 0.035 -0.002" euler="0 1.570796327 0"/>
              <geom class="lens" type="cylinder" size="0.012 0.004" pos="0.0062 -0.035 -0.002" euler="0 1.570796327 0"/>
              <!-- Hokuyo spindle (hokuyo_joint, continuous) is welded at angle 0: the lidar is unused. -->
              <body name="hokuyo_link" pos="-0.0446 0 0.088" gravcomp="1">
                <inertial pos="0.032428 0.0004084 -0.0041835" mass="0.057654"
                          fullinertia="3.7174e-05 4.2412e-05 4.167e-05 4.9927e-08 1.1015e-05 -9.8165e-09"/>
                <geom class="head" type="box" size="0.04 0.03 0.02119" pos="0.01885 0 -0.02119"/>
                <geom class="head" type="cylinder" size="0.024425 0.0235" pos="0.03 0 0.0235"/>
                <site name="head_hokuyo_frame" pos="0.03 0 0.015" size="0.005" group="4"/>
              </body>
            </body>
            <!-- Left arm: the table's rotated frames (pi about z at the shoulder); see header. -->
            <body name="l_clav" pos="0.1406 0.2256 0.4776" euler="0 0 3.141592654" gravcomp="1">
              <inertial pos="0 0 -0.084" mass="4.466"
                        fullinertia="0.011 0.009 0.004 0 0 0.004"/>
              <joint name="l_arm_shz" axis="0 0 1" range="-1.5708 0.785398"/>
              <geom class="link" type="cylinder" size="0.0555 0.07625" pos="0 -0.11 -0.248" euler="0 1.570796327 0"/>
              <geom class="link" type="cylinder" size="0.067 0.13" pos="0.005 -0.015 -0.08"/>
              <geom class="link" type="box" size="0.05 0.035 0.036" pos="0.004 -0.064 -0.247" euler="1.05 0 0"/>
              <body name="l_scap" pos="0 -0.11 -0.245" gravcomp="1">
                <inertial pos="0 0 0" mass="3.899"
                          fullinertia="0.00319 0.00583 0.00583 0 0 0"/>
                <joint name="l_arm_shx" axis="-1 0 0" range="-1.5708 1.5708"/>
                <geom class="link" type="cylinder" size="0.057 0.0525" pos="-0.005 -0.115 -0.014" euler="1.570796327 0 0"/>
                <geom class="link" type="box" size="0.08 0.085 0.04" pos="-0.005 -0.075 -0.015"/>
                <geom class="link" type="box" size="0.01 0.0145 0.009" pos="0.076 -0.0615 0.0128" euler="2.25 0 0"/>
                <geom class="link" type="box" size="0.014 0.045 0.025" pos="-0.075 0.015 0.019" euler="1 0 0"/>
                <body name="l_uarm" pos="0 -0.187 -0.016" gravcomp="1">
                  <inertial pos="0 0.065 0" mass="4.386"
                            fullinertia="0.00656 0.00358 0.00656 0 0 0"/>
                  <joint name="l_arm_ely" axis="0 -1 0" range="0 3.14159"/>
                  <geom class="link" type="cylinder" size="0.065 0.055" pos="0 -0.035 -0.005" euler="1.5708 0 0"/>
                  <geom class="link" type="box" size="0.025 0.035 0.075" pos="-0.01 -0.043 0.002" euler="0 1.570796327 0"/>
                  <body name="l_larm" pos="0 -0.119 0.0092" gravcomp="1">
                    <inertial pos="0 0 0" mass="3.248"
                              fullinertia="0.00265 0.00446 0.00446 0 0 0"/>
                    <joint name="l_arm_elx" axis="-1 0 0" range="0 2.35619"/>
                    <geom class="link" type="cylinder" size="0.051 0.02" pos="0 -0.075 -0.01" euler="-1.570796327 0 0"/>
                    <geom class="link" type="cylinder" size="0.045 0.0735" pos="-0.012 0 0.0025" euler="0 1.570796327 0"/>
                    <geom class="link" type="box" size="0.0125 0.0775 0.035" pos="-0.07 -0.077 -0.015"/>
                    <geom class="link" type="box" size="0.0125 0.03 0.03" pos="0.05 -0.067 -0.009"/>
                    <geom class="link" type="box" size="0.02 0.0575 0.025" pos="-0.032 -0.071 -0.06"/>
                    <geom class="link" type="box" size="0.0225 0.0275 0.0115" pos="0.03 0.01 -0.05"/>
                    <body name="l_ufarm" pos="0 -0.29955 -0.00921" euler="0 3.141592654 0" gravcomp="1">
                      <inertial pos="0.00015 0.08296 0.00037" mass="2.4798"
                                fullinertia="0.012731 0.002857 0.011948 0 0 0"/>
                      <joint name="l_arm_wry" axis="0 -1 0" range="-3.011 3.011"/>
                      <geom class="link" type="cylinder" size="0.053 0.05" pos="0 0.15 0" euler="1.57 0 0"/>
                      <geom class="link" type="box" size="0.04 0.045 0.055" pos="-0.001 0.07 0" euler="0 1.570796327 0"/>
                      <geom class="link" type="cylinder" size="0.04 0.0625" pos="0 0.005 0" euler="0 1.57 0"/>
                      <body name="l_lfarm" gravcomp="1">
                        <inertial pos="0.00017 -0.02515 0.00163" mass="0.648"
                                  fullinertia="0.000764 0.000429 0.000825 0 0 0"/>
                        <joint name="l_arm_wrx" axis="1 0 0" range="-1.7628 1.7628"/>
                        <geom class="link" type="cylinder" size="0.031 0.01" pos="0 -0.104 0" euler="1.570796327 0 0"/>
                        <geom class="link" type="cylinder" size="0.045 0.0075" pos="0 -0.087 0" euler="1.570796327 0 0"/>
                        <geom class="link" type="cylinder" size="0.052 0.0075" pos="0 -0.075 0" euler="1.570796327 0 0"/>
                        <geom class="link" type="cylinder" size="0.043 0.0135" pos="0 -0.052 0" euler="1.570796327 0 0"/>
                        <body name="l_hand" euler="0 3.141592654 0" gravcomp="1">
                          <inertial pos="0.00016 -0.08159 2e-05" mass="0.5839"
                                    fullinertia="0.000388 0.000477 0.000379 0 0 0"/>
                          <joint name="l_arm_wry2" axis="0 -1 0" range="-2.9671 2.9671"/>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
            <!-- Right arm: the controlled arm, with the gripper and the fingertip markers. -->
            <body name="r_clav" pos="0.1406 -0.2256 0.4776" gravcomp="1">
              <inertial pos="0 0 -0.084" mass="4.466"
                        fullinertia="0.011 0.009 0.004 0 0 0.004"/>
              <joint name="r_arm_shz" axis="0 0 1" range="-0.785398 1.5708"/>
              <geom class="link" type="cylinder" size="0.0555 0.07625" pos="0 -0.11 -0.248" euler="0 1.570796327 0"/>
              <geom class="link" type="cylinder" size="0.067 0.13" pos="0.005 -0.015 -0.08"/>
              <geom class="link" type="box" size="0.05 0.035 0.036" pos="0.004 -0.064 -0.247" euler="1.05 0 0"/>
              <body name="r_scap" pos="0 -0.11 -0.245" gravcomp="1">
                <inertial pos="0 0 0" mass="3.899"
                          fullinertia="0.00319 0.00583 0.00583 0 0 0"/>
                <joint name="r_arm_shx" axis="1 0 0" range="-1.5708 1.5708"/>
                <geom class="link" type="cylinder" size="0.057 0.0525" pos="-0.005 -0.115 -0.014" euler="1.570796327 0 0"/>
                <geom class="link" type="box" size="0.08 0.085 0.04" pos="-0.005 -0.075 -0.015"/>
                <geom class="link" type="box" size="0.01 0.0145 0.009" pos="0.076 -0.0615 0.0128" euler="2.25 0 0"/>
                <geom class="link" type="box" size="0.014 0.045 0.025" pos="-0.075 0.015 0.019" euler="1 0 0"/>
                <body name="r_uarm" pos="0 -0.187 -0.016" gravcomp="1">
                  <inertial pos="0 0.065 0" mass="4.386"
                            fullinertia="0.00656 0.00358 0.00656 0 0 0"/>
                  <joint name="r_arm_ely" axis="0 1 0" range="0 3.14159"/>
                  <geom class="link" type="cylinder" size="0.065 0.055" pos="0 -0.035 -0.005" euler="1.5708 0 0"/>
                  <geom class="link" type="box" size="0.025 0.035 0.075" pos="-0.01 -0.043 0.002" euler="0 1.570796327 0"/>
                  <body name="r_larm" pos="0 -0.119 0.0092" gravcomp="1">
                    <inertial pos="0 0 0" mass="3.248"
                              fullinertia="0.00265 0.00446 0.00446 0 0 0"/>
                    <joint name="r_arm_elx" axis="1 0 0" range="-2.35619 0"/>
                    <geom class="link" type="cylinder" size="0.051 0.02" pos="0 -0.075 -0.01" euler="-1.570796327 0 0"/>
                    <geom class="link" type="cylinder" size="0.045 0.0735" pos="-0.012 0 0.0025" euler="0 1.570796327 0"/>
                    <geom class="link" type="box" size="0.0125 0.0775 0.035" pos="-0.07 -0.077 -0.015"/>
                    <geom class="link" type="box" size="0.0125 0.03 0.03" pos="0.05 -0.067 -0.009"/>
                    <geom class="link" type="box" size="0.02 0.0575 0.025" pos="-0.032 -0.071 -0.06"/>
                    <geom class="link" type="box" size="0.0225 0.0275 0.0115" pos="0.03 0.01 -0.05"/>
                    <body name="r_ufarm" pos="0 -0.29955 -0.00921" gravcomp="1">
                      <inertial pos="0.00015 0.08296 0.00037" mass="2.4798"
                                fullinertia="0.012731 0.002857 0.011948 0 0 0"/>
                      <joint name="r_arm_wry" axis="0 1 0" range="-3.011 3.011"/>
                      <geom class="link" type="cylinder" size="0.053 0.05" pos="0 0.15 0" euler="1.57 0 0"/>
                      <geom class="link" type="box" size="0.04 0.045 0.055" pos="-0.001 0.07 0" euler="0 1.570796327 0"/>
                      <geom class="link" type="cylinder" size="0.04 0.0625" pos="0 0.005 0" euler="0 1.57 0"/>
                      <body name="r_lfarm" gravcomp="1">
                        <inertial pos="0.00017 -0.02515 0.00163" mass="0.648"
                                  fullinertia="0.000764 0.000429 0.000825 0 0 0"/>
                        <joint name="r_arm_wrx" axis="1 0 0" range="-1.7628 1.7628"/>
                        <geom class="link" type="cylinder" size="0.031 0.01" pos="0 -0.104 0" euler="1.570796327 0 0"/>
                        <geom class="link" type="cylinder" size="0.045 0.0075" pos="0 -0.087 0" euler="1.570796327 0 0"/>
                        <geom class="link" type="cylinder" size="0.052 0.0075" pos="0 -0.075 0" euler="1.570796327 0 0"/>
                        <geom class="link" type="cylinder" size="0.043 0.0135" pos="0 -0.052 0" euler="1.570796327 0 0"/>
                        <body name="r_hand" gravcomp="1">
                          <inertial pos="0.00016 -0.08159 2e-05" mass="0.5839"
                                    fullinertia="0.000388 0.000477 0.000379 0 0 0"/>
                          <joint name="r_arm_wry2" axis="0 1 0" range="-2.9671 2.9671"/>
                          <geom class="hand" type="cylinder" size="0.04 0.01" pos="0 -0.11 0" euler="1.570796327 0 0"/>
                          <!-- Simple 3-finger stand-in for the Robotiq hand (not in the table). Palm frame: palm +z
                               = r_hand -y (approach), palm +y = r_hand +z. Thumb A on palm +y, fingers B (x = +0.025)
                               and C (x = -0.025) on palm -y, each a hinge about palm x at the palm face, q = 0 open
                               (splayed 0.2 rad outward), q > 0 closes. A finger is a proximal segment to the
                               knuckle and a distal hook bent 0.6 rad inward that wraps past the equator of a
                               7 cm ball centred at the tcp (contact at q ~ 0.3 rad).
                               Markers: beside the knuckle on the hand's outer side, at the knuckle's height along
                               palm z (finger-frame offset (dx, d, d tan 0.2) from the knuckle, d outward): thumb A
                               dx = +0.02, d = 0.02; finger C (the finger on the head cameras' side of the hand
                               when reaching) dx = -0.01, d = 0.03, i.e. >= 0.028 m off the finger axes (capsule
                               0.007 + sphere 0.012 + a gap). Measured over random reaching poses after the walk:
                               C's marker is > 95 % visible in every in-view view, A's in 93 %; on finger B or on
                               the knuckles, finger C and the palm cut them in most views (mono8 centroid bias up
                               to ~2 px). The tcp is their midpoint (palm x -0.0075, y -0.0051: the 7 cm ball
                               grasp holds with the ball centred there). -->
                          <body name="r_palm" pos="0 -0.12 0" euler="1.570796327 0 0" gravcomp="1">
                            <inertial pos="0 0 0.03" mass="0.9" diaginertia="0.0015 0.0009 0.0015"/>
                            <geom class="hand" type="box" size="0.045 0.065 0.03" pos="0 0 0.03"/>
                            <site name="tcp" pos="-0.0075 -0.0051016942 0.1286046604" size="0.004" rgba="1 0 0 1" group="4"/>
                            <body name="r_finger_a" pos="0 0.05 0.06" euler="-0.2 0 0" gravcomp="1">
                              <inertial pos="0 0 0.045" mass="0.08" diaginertia="6e-05 6e-05 4e-06"/>
                              <joint name="r_finger_a_joint" class="finger" axis="1 0 0"/>
                              <geom class="finger" type="cylinder" size="0.011 0.011" euler="0 1.570796327 0"/>
                              <geom class="finger" fromto="0 0 0 0 0 0.07"/>
                              <geom class="finger" fromto="0 0 0.07 0 -0.01976248657 0.09888674652"/>
                              <geom class="marker" pos="0.02 0.02 0.0740542007"/>
                              <site name="fingertip_a" pos="0.02 0.02 0.0740542007" size="0.002" group="4"/>
                            </body>
                            <body name="r_finger_b" pos="0.025 -0.05 0.06" euler="0.2 0 0" gravcomp="1">
                              <inertial pos="0 0 0.045" mass="0.08" diaginertia="6e-05 6e-05 4e-06"/>
                              <joint name="r_finger_b_joint" class="finger" axis="-1 0 0"/>
                              <geom class="finger" type="cylinder" size="0.011 0.011" euler="0 1.570796327 0"/>
                              <geom class="finger" fromto="0 0 0 0 0 0.07"/>
                              <geom class="finger" fromto="0 0 0.07 0 0.01976248657 0.09888674652"/>
                            </body>
                            <body name="r_finger_c" pos="-0.025 -0.05 0.06" euler="0.2 0 0" gravcomp="1">
                              <inertial pos="0 0 0.045" mass="0.08" diaginertia="6e-05 6e-05 4e-06"/>
                              <joint name="r_finger_c_joint" class="finger" axis="-1 0 0"/>
                              <geom class="finger" type="cylinder" size="0.011 0.011" euler="0 1.570796327 0"/>
                              <geom class="finger" fromto="0 0 0 0 0 0.07"/>
                              <geom class="finger" fromto="0 0 0.07 0 0.01976248657 0.09888674652"/>
                              <geom class="marker" pos="-0.01 -0.03 0.0760813011"/>
                              <site name="fingertip_c" pos="-0.01 -0.03 0.0760813011" size="0.002" group="4"/>
                            </body>
                          </body>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
            <body name="l_situational_awareness_camera_link" pos="0.155 0.121 0.785" euler="0 0 1.309">
              <inertial pos="0 0 0" mass="0.1" diaginertia="1e-05 1e-05 1e-05"/>
              <site name="l_situational_awareness_camera" size="0.005" group="4"/>
            </body>
            <body name="r_situational_awareness_camera_link" pos="0.155 -0.121 0.785" euler="0 0 -1.309">
              <inertial pos="0 0 0" mass="0.1" diaginertia="1e-05 1e-05 1e-05"/>
              <site name="r_situational_awareness_camera" size="0.005" group="4"/>
            </body>
          </body>
        </body>
      </body>
      <body name="l_uglut" pos="0 0.089 0">
        <inertial pos="0.00529262 -0.00344732 0.00313046" mass="1.959"
                  fullinertia="0.00074276 0.000688179 0.00041242 -3.79607e-08 -2.79549e-05 -3.2735e-08"/>
        <joint name="l_leg_hpz" axis="0 0 1" range="-0.174358 0.786794"/>
        <geom class="link" type="box" size="0.025 0.05 0.05" pos="0.01 0.005 0" euler="0.52539 0 0"/>
        <geom class="link" type="cylinder" size="0.019841 0.040421"/>
        <body name="l_lglut">
          <inertial pos="0.0133341 0.0170484 -0.0312052" mass="0.898"
                    fullinertia="0.000691326 0.00126856 0.00106487 -2.24344e-05 2.50508e-06 0.000137862"/>
          <joint name="l_leg_hpx" axis="1 0 0" range="-0.523599 0.523599"/>
          <geom class="link" type="box" size="0.0625 0.025 0.04" pos="0.015 0.026 -0.028"/>
          <geom class="link" type="cylinder" size="0.02009687 0.030153" pos="0.05 0.027488 -0.067" euler="1.570796327 0 0"/>
          <geom class="link" type="cylinder" size="0.02 0.072" pos="0.0115 0 0" euler="0 1.570796327 0"/>
          <geom class="link" type="box" size="0.04875 0.0345 0.0515" pos="0.01 0.02 0.01"/>
          <body name="l_uleg" pos="0.05 0.0225 -0.066">
            <inertial pos="0 0 -0.21" mass="8.204"
                      fullinertia="0.09 0.09 0.02 0 0 0"/>
            <joint name="l_leg_hpy" axis="0 1 0" range="-1.61234 0.65764"/>
            <geom class="link" type="cylinder" size="0.09 0.075" pos="-0.0199 0.00585 -0.122"/>
            <geom class="link" type="cylinder" size="0.07 0.075" pos="-0.032 -0.005 -0.224" euler="0 -0.3 0"/>
            <geom class="link" type="cylinder" size="0.05 0.075" pos="0.003 0.015 -0.254" euler="-0.15 0.13 0"/>
            <geom class="link" type="box" size="0.035 0.019 0.075" pos="-0.007 -0.053 -0.052"/>
            <geom class="link" type="box" size="0.035 0.019 0.07" pos="-0.017 0.0595 -0.049"/>
            <body name="l_lleg" pos="-0.05 0 -0.374">
              <inertial pos="0.001 0 -0.187" mass="4.515"
                        fullinertia="0.077 0.076 0.01 0 -0.003 0"/>
              <joint name="l_leg_kny" axis="0 1 0" range="0 2.35637"/>
              <geom class="link" type="cylinder" size="0.07 0.2" pos="0.02 0.00295 -0.182" euler="0 0.1 0"/>
              <body name="l_talus" pos="0 0 -0.422">
                <inertial pos="0 0 0" mass="0.125"
                          fullinertia="1.01674e-05 8.42775e-06 1.30101e-05 0 0 0"/>
                <joint name="l_leg_aky" axis="0 1 0" range="-1 0.7"/>
                <geom class="link" type="cylinder" size="0.010181 0.014771" euler="0 1.570796327 0"/>
                <geom class="link" type="cylinder" size="0.010348 0.0050295" euler="1.570796327 0 0"/>
                <body name="l_foot">
                  <inertial pos="0.027 0 -0.067" mass="2.41"
                            fullinertia="0.002 0.007 0.008 0 0 0"/>
                  <joint name="l_leg_akx" axis="1 0 0" range="-0.8 0.8"/>
                  <geom class="foot" type="box" size="0.1135 0.0669435 0.025" pos="0.023 0 -0.049119"/>
                  <geom class="foot" type="box" size="0.05 0.04 0.01" pos="0.1225 0 -0.0641"/>
                  <!-- sole: Drake sole x, y; z = bottom of the DRCSim foot box -->
                  <site name="l_foot_sole" pos="0.0426 0.0017 -0.074119" size="0.005" group="4"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="r_uglut" pos="0 -0.089 0">
        <inertial pos="0.00529262 0.00344732 0.00313046" mass="1.959"
                  fullinertia="0.00074276 0.000688179 0.00041242 3.79607e-08 -2.79549e-05 3.2735e-08"/>
        <joint name="r_leg_hpz" axis="0 0 1" range="-0.786794 0.174358"/>
        <geom class="link" type="box" size="0.025 0.05 0.05" pos="0.01 -0.005 0" euler="-0.52539 0 0"/>
        <geom class="link" type="cylinder" size="0.019841 0.040421"/>
        <body name="r_lglut">
          <inertial pos="0.0133341 -0.0170484 -0.0312052" mass="0.898"
                    fullinertia="0.000691326 0.00126856 0.00106487 2.24344e-05 2.50508e-06 -0.000137862"/>
          <joint name="r_leg_hpx" axis="1 0 0" range="-0.523599 0.523599"/>
          <geom class="link" type="box" size="0.0625 0.025 0.04" pos="0.015 -0.026 -0.028"/>
          <geom class="link" type="cylinder" size="0.02009687 0.030153" pos="0.05 -0.027488 -0.067" euler="1.570796327 0 0"/>
          <geom class="link" type="cylinder" size="0.02 0.071" pos="0.0105 0 0" euler="0 1.570796327 0"/>
          <geom class="link" type="box" size="0.04875 0.0345 0.0515" pos="0.01 -0.02 0.01"/>
          <body name="r_uleg" pos="0.05 -0.0225 -0.066">
            <inertial pos="0 0 -0.21" mass="8.204"
                      fullinertia="0.09 0.09 0.02 0 0 0"/>
            <joint name="r_leg_hpy" axis="0 1 0" range="-1.61234 0.65764"/>
            <geom class="link" type="cylinder" size="0.09 0.075" pos="-0.0199 -0.00585 -0.122"/>
            <geom class="link" type="cylinder" size="0.07 0.075" pos="-0.032 0.005 -0.224" euler="0 -0.3 0"/>
            <geom class="link" type="cylinder" size="0.05 0.075" pos="0.003 -0.015 -0.254" euler="0.15 0.13 0"/>
            <geom class="link" type="box" size="0.035 0.019 0.075" pos="-0.007 0.053 -0.052"/>
            <geom class="link" type="box" size="0.035 0.019 0.07" pos="-0.017 -0.0595 -0.049"/>
            <body name="r_lleg" pos="-0.05 0 -0.374">
              <inertial pos="0.001 0 -0.187" mass="4.515"
                        fullinertia="0.077 0.076 0.01 0 -0.003 0"/>
              <joint name="r_leg_kny" axis="0 1 0" range="0 2.35637"/>
              <geom class="link" type="cylinder" size="0.07 0.2" pos="0.02 -0.00295 -0.182" euler="0 0.1 0"/>
              <body name="r_talus" pos="0 0 -0.422">
                <inertial pos="0 0 0" mass="0.125"
                          fullinertia="1.01674e-05 8.42775e-06 1.30101e-05 0 0 0"/>
                <joint name="r_leg_aky" axis="0 1 0" range="-1 0.7"/>
                <geom class="link" type="cylinder" size="0.010181 0.014771" euler="0 1.570796327 0"/>
                <geom class="link" type="cylinder" size="0.010348 0.0050295" euler="1.570796327 0 0"/>
                <body name="r_foot">
                  <inertial pos="0.027 0 -0.067" mass="2.41"
                            fullinertia="0.002 0.007 0.008 0 0 0"/>
                  <joint name="r_leg_akx" axis="1 0 0" range="-0.8 0.8"/>
                  <geom class="foot" type="box" size="0.1135 0.0669435 0.025" pos="0.023 0 -0.049119"/>
                  <geom class="foot" type="box" size="0.05 0.04 0.01" pos="0.1225 0 -0.0641"/>
                  <!-- sole: Drake sole x, y; z = bottom of the DRCSim foot box -->
                  <site name="r_foot_sole" pos="0.0426 -0.0017 -0.074119" size="0.005" group="4"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <tendon>
    <fixed name="r_grip">
      <joint joint="r_finger_a_joint" coef="0.333333333"/>
      <joint joint="r_finger_b_joint" coef="0.333333333"/>
      <joint joint="r_finger_c_joint" coef="0.333333334"/>
    </fixed>
  </tendon>

  <equality>
    <joint joint1="r_finger_b_joint" joint2="r_finger_a_joint" solimp="0.95 0.99 0.001" solref="0.005 1"/>
    <joint joint1="r_finger_c_joint" joint2="r_finger_a_joint" solimp="0.95 0.99 0.001" solref="0.005 1"/>
  </equality>

  <actuator>
    <position name="back_bkz" joint="back_bkz" kp="1060" kv="106" ctrlrange="-0.663225 0.663225" forcerange="-106 106"/>
    <position name="back_bky" joint="back_bky" kp="4450" kv="445" ctrlrange="-0.219388 0.538783" forcerange="-445 445"/>
    <position name="back_bkx" joint="back_bkx" kp="3000" kv="300" ctrlrange="-0.523599 0.523599" forcerange="-300 300"/>
    <position name="neck_ry" joint="neck_ry" kp="500" kv="50" ctrlrange="-0.602139 1.14319" forcerange="-25 25"/>
    <position name="l_arm_shz" joint="l_arm_shz" kp="1740" kv="174" ctrlrange="-1.5708 0.785398" forcerange="-87 87"/>
    <position name="l_arm_shx" joint="l_arm_shx" kp="1980" kv="198" ctrlrange="-1.5708 1.5708" forcerange="-99 99"/>
    <position name="l_arm_ely" joint="l_arm_ely" kp="1260" kv="126" ctrlrange="0 3.14159" forcerange="-63 63"/>
    <position name="l_arm_elx" joint="l_arm_elx" kp="2240" kv="224" ctrlrange="0 2.35619" forcerange="-112 112"/>
    <position name="l_arm_wry" joint="l_arm_wry" kp="500" kv="50" ctrlrange="-3.011 3.011" forcerange="-25 25"/>
    <position name="l_arm_wrx" joint="l_arm_wrx" kp="500" kv="50" ctrlrange="-1.7628 1.7628" forcerange="-25 25"/>
    <position name="l_arm_wry2" joint="l_arm_wry2" kp="500" kv="50" ctrlrange="-2.9671 2.9671" forcerange="-25 25"/>
    <position name="r_arm_shz" joint="r_arm_shz" kp="1740" kv="174" ctrlrange="-0.785398 1.5708" forcerange="-87 87"/>
    <position name="r_arm_shx" joint="r_arm_shx" kp="1980" kv="198" ctrlrange="-1.5708 1.5708" forcerange="-99 99"/>
    <position name="r_arm_ely" joint="r_arm_ely" kp="1260" kv="126" ctrlrange="0 3.14159" forcerange="-63 63"/>
    <position name="r_arm_elx" joint="r_arm_elx" kp="2240" kv="224" ctrlrange="-2.35619 0" forcerange="-112 112"/>
    <position name="r_arm_wry" joint="r_arm_wry" kp="500" kv="50" ctrlrange="-3.011 3.011" forcerange="-25 25"/>
    <position name="r_arm_wrx" joint="r_arm_wrx" kp="500" kv="50" ctrlrange="-1.7628 1.7628" forcerange="-25 25"/>
    <position name="r_arm_wry2" joint="r_arm_wry2" kp="500" kv="50" ctrlrange="-2.9671 2.9671" forcerange="-25 25"/>
    <position name="l_leg_hpz" joint="l_leg_hpz" kp="2750" kv="275" ctrlrange="-0.174358 0.786794" forcerange="-275 275"/>
    <position name="l_leg_hpx" joint="l_leg_hpx" kp="5300" kv="530" ctrlrange="-0.523599 0.523599" forcerange="-530 530"/>
    <position name="l_leg_hpy" joint="l_leg_hpy" kp="8400" kv="840" ctrlrange="-1.61234 0.65764" forcerange="-840 840"/>
    <position name="l_leg_kny" joint="l_leg_kny" kp="8900" kv="890" ctrlrange="0 2.35637" forcerange="-890 890"/>
    <position name="l_leg_aky" joint="l_leg_aky" kp="7400" kv="740" ctrlrange="-1 0.7" forcerange="-740 740"/>
    <position name="l_leg_akx" joint="l_leg_akx" kp="3600" kv="360" ctrlrange="-0.8 0.8" forcerange="-360 360"/>
    <position name="r_leg_hpz" joint="r_leg_hpz" kp="2750" kv="275" ctrlrange="-0.786794 0.174358" forcerange="-275 275"/>
    <position name="r_leg_hpx" joint="r_leg_hpx" kp="5300" kv="530" ctrlrange="-0.523599 0.523599" forcerange="-530 530"/>
    <position name="r_leg_hpy" joint="r_leg_hpy" kp="8400" kv="840" ctrlrange="-1.61234 0.65764" forcerange="-840 840"/>
    <position name="r_leg_kny" joint="r_leg_kny" kp="8900" kv="890" ctrlrange="0 2.35637" forcerange="-890 890"/>
    <position name="r_leg_aky" joint="r_leg_aky" kp="7400" kv="740" ctrlrange="-1 0.7" forcerange="-740 740"/>
    <position name="r_leg_akx" joint="r_leg_akx" kp="3600" kv="360" ctrlrange="-0.8 0.8" forcerange="-360 360"/>
    <position name="r_gripper" tendon="r_grip" kp="30" kv="1" ctrlrange="0 1.2" forcerange="-30 30"/>
  </actuator>

  <keyframe>
    <!-- zero legs, arms down -->
    <key name="stand"
         qpos="0 0 0.936119 1 0 0 0 0 0 0 0 0 -1.3 0 0.3 0 0 0 0 1.3 0 -0.3 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0"
         ctrl="0 0 0 0 0 -1.3 0 0.3 0 0 0 0 1.3 0 -0.3 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0"/>
    <!-- head pitched down, right hand forward in view of both head cameras -->
    <key name="reach"
         qpos="0 0 0.936119 1 0 0 0 0 0 0 0.9 0 -1.3 0 0.3 0 0 0 0.361 1.25 1.638 -2.23 -0.18 0.61 1.398 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0"
         ctrl="0 0 0 0.9 0 -1.3 0 0.3 0 0 0 0.361 1.25 1.638 -2.23 -0.18 0.61 1.398 0 0 0 0 0 0 0 0 0 0 0 0 0"/>
  </keyframe>

</mujoco>
