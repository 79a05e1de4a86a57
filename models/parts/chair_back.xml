<mujoco model="chair_back">
  <!-- Chair back: 240 x 200 x 12 mm extruded polystyrene (XPS) foam board (40 kg/m^3, the light end of building insulation board; see scenarios/chair.py for why). -->
  <!-- Part frame at the plate centre; the grasping peg (16 mm diameter, 50 mm long) stands on
       the +z face, so the part lies on its -z face with the peg up, to be picked from above.
       Uniform density (kg/m^3) on every geom: scenarios.parts_library derives mass and centre
       of mass from it. -->
  <worldbody>
    <body name="chair_back">
      <geom name="chair_back_plate" type="box" size="0.12 0.10 0.006" pos="0 0 0" density="40" rgba="0.64 0.46 0.30 1"/>
      <geom name="chair_back_peg" type="cylinder" size="0.008 0.025" pos="0 0 0.031" density="40" rgba="0.64 0.46 0.30 1"/>
    </body>
  </worldbody>
</mujoco>
