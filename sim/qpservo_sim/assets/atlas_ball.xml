<!--
  A racquetball (57 mm, 40 g) on a short stand for Atlas: ball centre 0.16 m above the
  stand's foot. A magenta tape disc with a dark cross (the paper's "black X" that gives
  the clicked patch texture in grayscale) sits on the ball's +x side, 60 degrees up;
  the scene turns it towards Atlas, whose head sees it nearly face-on from above. Magenta, never yellow: yellow is the fingertip markers'
  colour (in mono8 the tape is mid-grey, well below the markers' brightness).
  The `marker` site is the grasp point the tape marks: the ball centre.
  Bodies: `stand` (fixed), `object` (free).
-->
<mujoco model="atlas_ball">
  <asset>
    <material name="ball" rgba="0.85 0.12 0.10 1" specular="0.3"/>
    <material name="stand" rgba="0.22 0.24 0.27 1" specular="0.1"/>
    <material name="tape" rgba="0.70 0.15 0.65 1" emission="0.05" specular="0"/>
    <material name="ink" rgba="0.05 0.02 0.05 1" specular="0"/>
  </asset>
  <worldbody>
    <body name="stand">
      <geom type="cylinder" size="0.05 0.005" pos="0 0 0.005" material="stand"/>
      <geom type="cylinder" size="0.012 0.0625" pos="0 0 0.0675" material="stand"/>
      <geom type="cylinder" size="0.02 0.003" pos="0 0 0.1285" material="stand"/>
    </body>
    <body name="object" pos="0 0 0.16">
      <freejoint/>
      <geom name="ball" type="sphere" size="0.0285" mass="0.04" material="ball"
            friction="1.2 0.02 0.002" solref="0.004 1" solimp="0.95 0.99 0.001" condim="6"/>
      <body name="tape" pos="0.0146 0 0.02529" zaxis="0.5 0 0.866">
        <geom type="cylinder" size="0.013 0.0015" material="tape" contype="0" conaffinity="0" mass="0"/>
        <geom type="box" size="0.0095 0.0018 0.0017" pos="0 0 0.0003" euler="0 0 0.785398"
              material="ink" contype="0" conaffinity="0" mass="0"/>
        <geom type="box" size="0.0095 0.0018 0.0017" pos="0 0 0.0003" euler="0 0 -0.785398"
              material="ink" contype="0" conaffinity="0" mass="0"/>
      </body>
      <site name="marker" pos="0 0 0" size="0.003" group="4"/>
    </body>
  </worldbody>
</mujoco>
