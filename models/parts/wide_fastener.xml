<mujoco model="wide_fastener">
  <!-- Wide fastener: the angle bracket of fastener.xml with a foot 95 mm wide instead of 60 mm, 12 mm extruded polystyrene (XPS) foam board (40 kg/m^3; see scenarios/chair.py for why). -->
  <!-- Part frame at the centre of the 120 x 60 mm footprint of fastener.xml (the web's position
       is the same: its +y face 30 mm from the frame), the foot extended 35 mm on the side away
       from the web (foot 120 x 95 x 12 mm, lying on the floor on its -z face). Two grasping
       pegs (16 mm diameter, 50 mm long) stand on the foot 90 mm apart, their axes 87 mm from
       the web's outer face (fastener.xml: 52 mm), so that in the chair's "chair" the gripper
       holding a peg end-on can reach into the corner of the back and the left side with its
       forearm clear of the left side. The web's top edge is a rim. Uniform density (kg/m^3) on
       every geom: scenarios.parts_library derives mass and centre of mass from it. -->
  <worldbody>
    <body name="wide_fastener">
      <geom name="wide_fastener_foot" type="box" size="0.06 0.0475 0.006" pos="0 -0.0175 0" density="40" rgba="0.55 0.55 0.60 1"/>
      <geom name="wide_fastener_web" type="box" size="0.06 0.006 0.02" pos="0 0.024 0.026" density="40" rgba="0.55 0.55 0.60 1"/>
      <geom name="wide_fastener_peg_front" type="cylinder" size="0.008 0.025" pos="0.045 -0.057 0.031" density="40" rgba="0.55 0.55 0.60 1"/>
      <geom name="wide_fastener_peg_back" type="cylinder" size="0.008 0.025" pos="-0.045 -0.057 0.031" density="40" rgba="0.55 0.55 0.60 1"/>
    </body>
  </worldbody>
</mujoco>
