<mujoco model="grid_plate">
  <!-- Square plate of the grids: 220 x 220 x 12 mm foam board (25 kg/m^3, about 15 g), peg
       35 mm in from one corner, as on the stairs' square plate. Larger than the stairs' 150 mm
       plate so that five YouBots (0.57 x 0.36 m chassis) find room around one 2 x 2 cell of
       the grid; lighter so that one gripper holds the grids' partial sheets for longer. -->
  <!-- Part frame at the plate centre; the grasping peg (16 mm diameter, 50 mm long) stands on
       the +z face, so the part lies on its -z face with the peg up, to be picked from above.
       Uniform density (kg/m^3) on every geom: scenarios.parts_library derives mass and centre
       of mass from it. -->
  <worldbody>
    <body name="grid_plate">
      <geom name="grid_plate_plate" type="box" size="0.11 0.11 0.006" pos="0 0 0" density="25" rgba="0.35 0.55 0.75 1"/>
      <geom name="grid_plate_peg" type="cylinder" size="0.008 0.025" pos="0.075 0.075 0.031" density="25" rgba="0.35 0.55 0.75 1"/>
    </body>
  </worldbody>
</mujoco>
