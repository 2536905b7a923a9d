<!--
  A keyboard box standing on its end: 2 cm deep (x, towards the cameras), 4 cm
  thick (y, across the fingers), 18 cm tall, 0.2 kg. No deeper than the fingers' markers
  reach, so the held box never hides a fingertip marker from the cameras while the
  gripper turns (a 6 cm deep box did, in about one run in three). Picked with a vertical
  (top-down) approach; the blue tape on its front face marks the grasp point, the
  `marker` site on the box's mid-plane 2.5 cm below the top.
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
      <geom name="box" type="box" size="0.01 0.02 0.09" mass="0.2" material="box"
            friction="1.2 0.02 0.002" solref="0.004 1" solimp="0.95 0.99 0.001" condim="4"/>
      <geom name="tape" type="cylinder" size="0.009 0.0015" pos="0.0115 0 0.065" zaxis="1 0 0"
            material="tape" contype="0" conaffinity="0" mass="0"/>
      <site name="marker" pos="0 0 0.065" size="0.003" group="4"/>
    </body>
  </worldbody>
</mujoco>
