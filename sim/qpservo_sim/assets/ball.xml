<!--
  A racquetball (57 mm, 40 g) resting on a stand, ball centre `height` above the
  stand's foot (here 0.22 m). The blue tape marker sits on the ball's +x side,
  15 degrees up; scenes turn it towards the cameras (above the ball); the `marker` site is the grasp point the
  tape marks: the ball centre, which projects within ~1 px of the tape's centre.
  Bodies: `stand` (fixed), `object` (free).
-->
<mujoco model="ball">
  <asset>
    <material name="ball" rgba="0.85 0.12 0.10 1" specular="0.3"/>
    <material name="stand" rgba="0.22 0.24 0.27 1" specular="0.1"/>
    <material name="tape" rgba="0.0 0.35 1.0 1" emission="0.5" specular="0"/>
  </asset>
  <worldbody>
    <body name="stand">
      <geom type="cylinder" size="0.06 0.005" pos="0 0 0.005" material="stand"/>
      <geom type="cylinder" size="0.012 0.095" pos="0 0 0.1" material="stand"/>
      <geom type="cylinder" size="0.02 0.003" pos="0 0 0.1935" material="stand"/>
    </body>
    <body name="object" pos="0 0 0.2252">
      <freejoint/>
      <geom name="ball" type="sphere" size="0.0285" mass="0.04" material="ball"
            friction="1.2 0.02 0.002" solref="0.004 1" solimp="0.95 0.99 0.001" condim="6"/>
      <geom name="tape" type="cylinder" size="0.009 0.0015" pos="0.02656 0 0.00712" zaxis="0.966 0 0.259"
            material="tape" contype="0" conaffinity="0" mass="0"/>
      <site name="marker" pos="0 0 0" size="0.003" group="4"/>
    </body>
  </worldbody>
</mujoco>
