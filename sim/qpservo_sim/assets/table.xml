<!--
  The Panda's stage: a floor, the table the robot is bolted to (top surface at
  z = 0, the robot base at the world origin facing +x) and shadowless lights.
  No textures: on the CPU renderer a textured floor costs more than the whole robot.
  Scenes attach it at the world origin. Primitive geometry only: CPU rendering.
-->
<mujoco model="table">
  <asset>
    <material name="floor" rgba="0.30 0.32 0.34 1" specular="0"/>
    <material name="table" rgba="0.55 0.42 0.30 1" specular="0.05"/>
    <material name="wall" rgba="0.62 0.66 0.70 1" specular="0"/>
  </asset>
  <worldbody>
    <light name="key" pos="1.5 0 2.5" dir="-0.4 0 -1" diffuse="0.75 0.75 0.75" castshadow="false"/>
    <light name="fill" pos="-0.5 0 2.0" dir="0.3 0 -1" diffuse="0.35 0.35 0.35" castshadow="false"/>
    <geom name="floor" type="plane" size="4 4 0.1" pos="0 0 -0.75" material="floor"/>
    <geom name="backdrop" type="box" size="0.02 2.5 1.2" pos="-1.2 0 0.45" material="wall"
          contype="0" conaffinity="0"/>
    <body name="table">
      <geom name="table_top" type="box" size="0.65 0.75 0.02" pos="0.35 0 -0.02" material="table"/>
      <geom type="box" size="0.03 0.03 0.365" pos="-0.25 -0.7 -0.405" material="table"/>
      <geom type="box" size="0.03 0.03 0.365" pos="-0.25 0.7 -0.405" material="table"/>
      <geom type="box" size="0.03 0.03 0.365" pos="0.95 -0.7 -0.405" material="table"/>
      <geom type="box" size="0.03 0.03 0.365" pos="0.95 0.7 -0.405" material="table"/>
    </body>
  </worldbody>
</mujoco>
