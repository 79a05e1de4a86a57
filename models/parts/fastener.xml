<mujoco model="fastener">
  <!-- Fastener: an angle bracket (cleat) 120 mm long, 12 mm extruded polystyrene (XPS) foam board (40 kg/m^3, the light end of building insulation board; see scenarios/chair.py for why). -->
  <!-- Part frame at the centre of the foot (120 x 60 x 12 mm, lying on the floor on its -z face).
       The web (120 x 12 x 40 mm) stands on the foot's +y edge: in the goal its +y face is pressed
       onto a chair side's outer face, the foot sticking out horizontally below it. Two grasping
       pegs (16 mm diameter, 50 mm long) stand on the foot 90 mm apart, 40 mm clear of the web (their
       axes 52 mm from the web's outer face: the YouBot's wrist is 98.7 mm wide along its
       pitch axis, so a gripper holding a peg end-on beside that face needs 49.4 mm), so
       a gripper fits around either peg from above, on the floor and on the chair alike, and two
       grippers can hold the bracket at once for a hand-off. The web's top edge is a rim that can
       be picked from above on the floor. Uniform density (kg/m^3) on every geom:
       scenarios.parts_library derives mass and centre of mass from it. -->
  <worldbody>
    <body name="fastener">
      <geom name="fastener_foot" type="box" size="0.06 0.03 0.006" pos="0 0 0" density="40" rgba="0.55 0.55 0.60 1"/>
      <geom name="fastener_web" type="box" size="0.06 0.006 0.02" pos="0 0.024 0.026" density="40" rgba="0.55 0.55 0.60 1"/>
      <geom name="fastener_peg_front" type="cylinder" size="0.008 0.025" pos="0.045 -0.022 0.031" density="40" rgba="0.55 0.55 0.60 1"/>
      <geom name="fastener_peg_back" type="cylinder" size="0.008 0.025" pos="-0.045 -0.022 0.031" density="40" rgba="0.55 0.55 0.60 1"/>
    </body>
  </worldbody>
</mujoco>
