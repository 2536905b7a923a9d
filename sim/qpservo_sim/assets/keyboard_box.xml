<!--
  A keyboard box standing on its end: 4 cm deep (x, towards the cameras), 4 cm
  thick (y, across the fingers), 18 cm tall, 0.2 kg. The depth is a compromise: along
  the cameras' axis the stereo pair resolves ~14 mm per pixel of disparity, so the
  user's click noise (0.7 px per image) alone puts the fingers ~1.4 cm (1 sigma) before
  or behind the clicked point; a 2 cm deep box was then grasped on its edge and knocked
  over at one seed in three (seed 2), and a 6 cm deep box hid a fingertip marker while
  the gripper turned (one run in three). Picked with a vertical (top-down) approach; the
  blue tape on its front face marks the grasp point, the `marker` site on the box's
  mid-plane 2.5 cm below the top.
  Bodies: `object` (free).
-->
<mujoco model="keyboard_box">
  <asset>
    <material name="box" rgba="0.15 0.55 0.30 1" specular="0.1"/>
    <material name="tape" rgba="0.0 0.35 1.0 1" emission="0.5" specular="0"/>
  </asset>
  <worldbody>
    <body name="object" pos="0 0 0.0901">
      <freejoint/>
      <geom name="box" type="box" size="0.02 0.02 0.09" mass="0.2" material="box"
            friction="1.2 0.02 0.002" solref="0.004 1" solimp="0.95 0.99 0.001" condim="4"/>
      <geom name="tape" type="cylinder" size="0.009 0.0015" pos="0.0215 0 0.065" zaxis="1 0 0"
            material="tape" contype="0" conaffinity="0" mass="0"/>
      <site name="marker" pos="0 0 0.065" size="0.003" group="4"/>
    </body>
  </worldbody>
</mujoco>
