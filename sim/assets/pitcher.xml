<!--
  A pitcher (0.3 kg) whose handle faces +x (towards the cameras): a vertical bar
  joined to the body by two stubs. The blue tape is on the bar's front; the
  `marker` site is the grasp point it marks, the bar's axis 5.5 cm below the upper
  stub, so a top-down grasp (fingers across the bar) clears the stub with the hand.
  Bodies: `object` (free).
-->
<mujoco model="pitcher">
  <asset>
    <material name="pitcher" rgba="0.92 0.92 0.88 1" specular="0.3"/>
    <material name="tape" rgba="0.0 0.35 1.0 1" emission="0.5" specular="0"/>
  </asset>
  <worldbody>
    <body name="object" pos="0 0 0.001">
      <freejoint/>
      <geom type="cylinder" size="0.06 0.1" pos="0 0 0.1" mass="0.25" material="pitcher"
            friction="1 0.02 0.002" solref="0.004 1" solimp="0.95 0.99 0.001"/>
      <geom type="capsule" fromto="0.055 0 0.17 0.105 0 0.17" size="0.009" mass="0.01"
            material="pitcher"/>
      <geom type="capsule" fromto="0.055 0 0.05 0.105 0 0.05" size="0.009" mass="0.01"
            material="pitcher"/>
      <geom name="handle" type="capsule" fromto="0.105 0 0.05 0.105 0 0.17" size="0.01" mass="0.03"
            material="pitcher" friction="1.5 0.02 0.002" solref="0.004 1" solimp="0.95 0.99 0.001" condim="4"/>
      <geom name="tape" type="cylinder" size="0.008 0.0015" pos="0.1155 0 0.115" zaxis="1 0 0"
            material="tape" contype="0" conaffinity="0" mass="0"/>
      <site name="marker" pos="0.105 0 0.115" size="0.003" group="4"/>
    </body>
  </worldbody>
</mujoco>
