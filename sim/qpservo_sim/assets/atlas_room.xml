<!--
  Atlas's stage: a floor, a table 1.5 m ahead of where Atlas starts (top at z = 0.90 m,
  front edge at x = 0.42 m) and shadowless lights. World frame: floor at z = 0, Atlas walks
  along +x and ends (nominally) with its pelvis above the origin.
  The floor does not collide (contype/conaffinity 4): the legs and base are scripted
  (qpservo_sim.motion), so foot contacts would only make the leg servos fight the script.
  Primitive geometry only: CPU rendering.
-->
<mujoco model="atlas_room">
  <asset>
    <material name="floor" rgba="0.30 0.32 0.34 1" specular="0"/>
    <material name="table" rgba="0.55 0.42 0.30 1" specular="0.05"/>
    <material name="wall" rgba="0.62 0.66 0.70 1" specular="0"/>
  </asset>
  <worldbody>
    <light name="key" pos="0.2 -0.5 2.8" dir="0.2 0.2 -1" diffuse="0.75 0.75 0.75" castshadow="false"/>
    <light name="fill" pos="-1.5 0.5 2.5" dir="0.4 0 -1" diffuse="0.35 0.35 0.35" castshadow="false"/>
    <geom name="floor" type="plane" size="5 5 0.1" material="floor" contype="4" conaffinity="4"/>
    <geom name="backdrop" type="box" size="0.02 3.0 1.5" pos="2.6 0 1.5" material="wall"
          contype="0" conaffinity="0"/>
    <body name="table">
      <geom name="table_top" type="box" size="0.35 0.6 0.02" pos="0.77 0 0.88" material="table"/>
      <geom type="box" size="0.03 0.03 0.43" pos="0.47 -0.55 0.43" material="table"/>
      <geom type="box" size="0.03 0.03 0.43" pos="0.47 0.55 0.43" material="table"/>
      <geom type="box" size="0.03 0.03 0.43" pos="1.07 -0.55 0.43" material="table"/>
      <geom type="box" size="0.03 0.03 0.43" pos="1.07 0.55 0.43" material="table"/>
    </body>
  </worldbody>
</mujoco>
