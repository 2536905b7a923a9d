<!--
  Where the keyboard box is put down lying on its side: a blue tape square on
  the table. The `marker` site is the TCP goal for placing, 2.1 cm above the tape
  (the box's half thickness plus clearance), so marker_px sits a few pixels above
  the tape in the images. Bodies: `object` (fixed).
-->
<mujoco model="place_spot">
  <asset>
    <material name="tape" rgba="0.0 0.35 1.0 1" emission="0.5" specular="0"/>
  </asset>
  <worldbody>
    <body name="object">
      <geom name="tape" type="box" size="0.03 0.03 0.0008" pos="0 0 0.0008" material="tape"
            contype="0" conaffinity="0"/>
      <site name="marker" pos="0 0 0.021" size="0.003" group="4"/>
    </body>
  </worldbody>
</mujoco>
