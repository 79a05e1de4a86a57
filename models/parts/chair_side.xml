<mujoco model="chair_side">
  <!-- Chair side panel: 280 x 240 x 12 mm extruded polystyrene (XPS) foam board (40 kg/m^3, the light end of building insulation board; see scenarios/chair.py for why). -->
  <!-- Part frame at the plate centre; the grasping peg (16 mm diameter, 50 mm long) stands on
       the +z face, so the part lies on its -z face with the peg up, to be picked from above.
       Uniform density (kg/m^3) on every geom: scenarios.parts_library derives mass and centre
       of mass from it. -->
  <worldbody>
    <body name="chair_side">
      <geom name="chair_side_plate" type="box" size="0.14 0.12 0.006" pos="0 0 0" density="40" rgba="0.72 0.52 0.34 1"/>
      <geom name="chair_side_peg" type="cylinder" size="0.008 0.025" pos="0 0 0.031" density="40" rgba="0.72 0.52 0.34 1"/>
    </body>
  </worldbody>
</mujoco>
