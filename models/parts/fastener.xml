<mujoco model="fastener">
  <!-- Fastener (cleat): 50 x 50 x 12 mm base plate pressed onto a panel, peg outward. -->
  <!-- Part frame at the plate centre; the grasping peg (16 mm diameter, 50 mm long) stands on
       the +z face, so the part lies on its -z face with the peg up, to be picked from above.
       Uniform density (kg/m^3) on every geom: scenarios.parts_library derives mass and centre
       of mass from it. -->
  <worldbody>
    <body name="fastener">
      <geom name="fastener_plate" type="box" size="0.025 0.025 0.006" pos="0 0 0" density="150" rgba="0.55 0.55 0.60 1"/>
      <geom name="fastener_peg" type="cylinder" size="0.008 0.025" pos="0 0 0.031" density="150" rgba="0.55 0.55 0.60 1"/>
    </body>
  </worldbody>
</mujoco>
