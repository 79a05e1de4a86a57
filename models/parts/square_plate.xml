<mujoco model="square_plate">
  <!-- Square plate of the stairs: 150 x 150 x 12 mm foam board (100 kg/m^3), peg off-centre toward one corner. -->
  <!-- Part frame at the plate centre; the grasping peg (16 mm diameter, 50 mm long) stands on
       the +z face, so the part lies on its -z face with the peg up, to be picked from above.
       Uniform density (kg/m^3) on every geom: scenarios.parts_library derives mass and centre
       of mass from it. -->
  <worldbody>
    <body name="square_plate">
      <geom name="square_plate_plate" type="box" size="0.075 0.075 0.006" pos="0 0 0" density="100" rgba="0.35 0.55 0.75 1"/>
      <geom name="square_plate_peg" type="cylinder" size="0.008 0.025" pos="0.04 0.04 0.031" density="100" rgba="0.35 0.55 0.75 1"/>
    </body>
  </worldbody>
</mujoco>
