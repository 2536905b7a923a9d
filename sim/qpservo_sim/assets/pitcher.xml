<!--
  A pitcher (0.3 kg) whose handle faces +x (towards the cameras): a vertical flat
  strap (3 cm deep radially, 1.4 cm across) joined to the body by two stubs, its
  top rising 3 cm above the rim (0.20 m). The strap's depth tolerates the ~1-2 cm
  depth error that a 1-2 px stereo error allows at 1.6 m.
  A top-down grasp (fingers across the bar) takes the bar above the upper stub:
  with the TCP on the `marker` site (bar axis, 2.5 cm below its top) the pads
  (+/- 9 mm) clear the stub by 2.7 cm and the hand's lower face (4.4 cm above
  the TCP) clears the bar's top and the rim. Lower down, the hand would hit the
  upper stub, which runs under it from the bar to the body. The blue tape is on
  the bar's front at the marker. Bodies: `object` (free).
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
      <geom type="box" size="0.02 0.007 0.008" pos="0.07 0 0.17" mass="0.01" material="pitcher"/>
      <geom type="box" size="0.02 0.007 0.008" pos="0.07 0 0.05" mass="0.01" material="pitcher"/>
      <geom name="handle" type="box" size="0.015 0.007 0.09" pos="0.105 0 0.14" mass="0.03"
            material="pitcher" friction="1.5 0.02 0.002" solref="0.004 1" solimp="0.95 0.99 0.001" condim="4"/>
      <geom name="tape" type="cylinder" size="0.008 0.0015" pos="0.1215 0 0.215" zaxis="1 0 0"
            material="tape" contype="0" conaffinity="0" mass="0"/>
      <site name="marker" pos="0.105 0 0.215" size="0.003" group="4"/>
    </body>
  </worldbody>
</mujoco>
