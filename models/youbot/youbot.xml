<mujoco model="youbot">
  <!--
    KUKA YouBot (omnidirectional base + 5-DOF arm + two-finger gripper) from primitive geoms.
    Numbers from the public youbot_description URDF; README.md in this folder says where each
    number comes from (efforts, damping, finger force). SI units, radians. Arm joints: total
    actuator torque (servo + feed-forward motor + gravity compensation) clamped at the URDF
    efforts by actuatorfrcrange, so an overloaded arm sags.

    Frames: base_link sits 0.0815 m above the floor; its planar joints base_x, base_y, base_yaw make
    qpos[0:3] the world pose of base_link when the robot is attached at the world origin. The arm
    chain repeats the URDF joint origins, rpy and axes exactly (cell/kinematics.py mirrors it).
    Site tcp: 0.0564 m along arm_link_5 z, midway along the finger pads (0.0339 to 0.0789 m);
    z = approach, y = closing. Collision geoms are boxes and cylinders that cover the
    description's collision meshes (README.md gives each mesh's extent in its link frame).

    Collision bits (contype / conaffinity). MuJoCo makes a contact when
    (contype_a & conaffinity_b) or (contype_b & conaffinity_a) is non-zero. The bits are named
    once in Python (cell/collision_bits.py, ModelBit); MJCF needs integers, so each combination
    is a default class named for what it touches:

      bit  name     meaning
      1    ROBOT    a robot's collision geom
      2    PART     a part's collision geom
      4    STATIC   the floor and fixed bodies

      class                      geoms                       contype      conaffinity
      robot_touching_all         arm links, palm, fingers    1 ROBOT      7 ROBOT|PART|STATIC
      robot_touching_robot_part  chassis and wheels          1 ROBOT      3 ROBOT|PART
      static_touching_part       floor (scene.xml)           4 STATIC     2 PART
      (parts, set by cell/world.py)                          2 PART       7 ROBOT|PART|STATIC
      visual                     visual geoms                0            0

    So robots touch robots and parts; arm links and gripper touch the floor; the base never does
    (it floats on its planar joints). The floor's conaffinity must not contain ROBOT, otherwise
    the base's contype ROBOT would pair with it. A static obstacle that should also stop the base
    uses contype STATIC conaffinity ROBOT|PART (4 / 3). Visual geoms: group 2; collision
    geoms group 3. Parent-child pairs are filtered by MuJoCo; the fingers touch each other when
    closed, and the shoulder (arm_link_2) rotates 3 mm above arm_link_0 and
    arm_link_1 sits on the chassis: these three grandparent pairs are excluded below.
  -->
  <compiler angle="radian" autolimits="true"/>

  <option integrator="implicitfast" timestep="0.0025"/>

  <default>
    <default class="youbot">
      <joint damping="1" armature="0.01"/>
      <geom friction="1 0.005 0.0001" solref="0.005 1"/>
      <position inheritrange="1"/>
      <site group="4" rgba="1 0.2 0.2 1" size="0.005"/>
      <default class="visual">
        <geom type="capsule" contype="0" conaffinity="0" group="2" density="0" material="youbot_orange"/>
      </default>
      <default class="robot_touching_all">
        <geom contype="1" conaffinity="7" group="3" density="0" rgba="0.9 0.3 0.3 0.4"/>
        <default class="robot_touching_robot_part">
          <geom contype="1" conaffinity="3"/>
        </default>
        <default class="collision_finger">
          <geom type="box" friction="2 0.05 0.001" condim="4"/>
        </default>
      </default>
      <default class="base_slide">
        <joint type="slide" damping="1500" armature="1"/>
        <position kp="20000" forcerange="-5000 5000" inheritrange="0"/>
      </default>
      <default class="base_yaw">
        <joint type="hinge" damping="120" armature="0.5"/>
        <position kp="3000" forcerange="-1000 1000" inheritrange="0"/>
      </default>
      <default class="arm_large">
        <joint type="hinge" damping="1" armature="0.3" actuatorfrcrange="-9.5 9.5"
          actuatorgravcomp="true"/>
        <position kp="3000" kv="69" forcerange="-9.5 9.5"/>
      </default>
      <default class="arm_medium">
        <joint type="hinge" damping="1" armature="0.15" actuatorfrcrange="-6 6"
          actuatorgravcomp="true"/>
        <position kp="2500" kv="49" forcerange="-6 6"/>
      </default>
      <default class="arm_wrist">
        <joint type="hinge" damping="1" armature="0.1" actuatorfrcrange="-2 2"
          actuatorgravcomp="true"/>
        <position kp="1500" kv="29" forcerange="-2 2"/>
      </default>
      <default class="arm_roll">
        <joint type="hinge" damping="0.5" armature="0.05" actuatorfrcrange="-1 1"
          actuatorgravcomp="true"/>
        <position kp="300" kv="5.5" forcerange="-1 1"/>
      </default>
      <default class="finger">
        <joint type="slide" damping="1" armature="0.05" range="0 0.0115" actuatorfrcrange="-1 1"/>
        <position kp="1000" kv="19" forcerange="-1 1"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="youbot_orange" rgba="0.95 0.45 0.05 1"/>
    <material name="youbot_grey" rgba="0.35 0.35 0.38 1"/>
    <material name="youbot_dark" rgba="0.12 0.12 0.12 1"/>
    <material name="youbot_metal" rgba="0.7 0.7 0.72 1"/>
  </asset>

  <worldbody>
    <body name="base_link" pos="0 0 0.0815" childclass="youbot">
      <joint name="base_x" class="base_slide" axis="1 0 0"/>
      <joint name="base_y" class="base_slide" axis="0 1 0"/>
      <joint name="base_yaw" class="base_yaw" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="22" diaginertia="0.256 0.614 0.833"/>
      <geom name="chassis_visual" class="visual" type="box" size="0.285 0.18 0.05" material="youbot_grey"/>
      <geom name="plate_visual" class="visual" type="box" size="0.24 0.15 0.004" pos="0 0 0.054"
        material="youbot_dark"/>
      <geom name="wheel_fl_visual" class="visual" type="cylinder" size="0.0475"
        fromto="0.228 0.123 -0.034 0.228 0.193 -0.034" material="youbot_dark"/>
      <geom name="wheel_fr_visual" class="visual" type="cylinder" size="0.0475"
        fromto="0.228 -0.123 -0.034 0.228 -0.193 -0.034" material="youbot_dark"/>
      <geom name="wheel_rl_visual" class="visual" type="cylinder" size="0.0475"
        fromto="-0.228 0.123 -0.034 -0.228 0.193 -0.034" material="youbot_dark"/>
      <geom name="wheel_rr_visual" class="visual" type="cylinder" size="0.0475"
        fromto="-0.228 -0.123 -0.034 -0.228 -0.193 -0.034" material="youbot_dark"/>
      <geom name="chassis" class="robot_touching_robot_part" type="box" size="0.285 0.18 0.05"/>
      <geom name="wheel_fl" class="robot_touching_robot_part" type="cylinder" size="0.0475"
        fromto="0.228 0.123 -0.034 0.228 0.193 -0.034"/>
      <geom name="wheel_fr" class="robot_touching_robot_part" type="cylinder" size="0.0475"
        fromto="0.228 -0.123 -0.034 0.228 -0.193 -0.034"/>
      <geom name="wheel_rl" class="robot_touching_robot_part" type="cylinder" size="0.0475"
        fromto="-0.228 0.123 -0.034 -0.228 0.193 -0.034"/>
      <geom name="wheel_rr" class="robot_touching_robot_part" type="cylinder" size="0.0475"
        fromto="-0.228 -0.123 -0.034 -0.228 -0.193 -0.034"/>

      <body name="arm_link_0" pos="0.143 0 0.046" gravcomp="1">
        <inertial pos="0.012 0 0.04" mass="0.961" diaginertia="0.00169 0.00169 0.00235"/>
        <geom name="arm_link_0_visual" class="visual" type="box" size="0.1032 0.0933 0.0391"
          pos="0.0137 -0.0004 0.0065"/>
        <geom name="arm_link_0_collision" class="robot_touching_all" type="box"
          size="0.1032 0.0933 0.0391" pos="0.0137 -0.0004 0.0065"/>

        <body name="arm_link_1" pos="0.024 0 0.096" euler="0 0 2.9670597283903604" gravcomp="1">
          <joint name="joint1" class="arm_large" axis="0 0 -1" range="0 5.8992"/>
          <inertial pos="0.015 0 0.0165" mass="1.39" diaginertia="0.00158 0.00158 0.00232"/>
          <geom name="arm_link_1_visual" class="visual" type="cylinder" size="0.085 0.0285"
            pos="0 0 -0.0215"/>
          <geom name="arm_link_1_bracket_visual" class="visual" type="box" size="0.0331 0.0254 0.0246"
            pos="0.0368 0.0202 0.0316" material="youbot_grey"/>
          <geom name="arm_link_1_collision" class="robot_touching_all" type="cylinder"
            size="0.085 0.0285" pos="0 0 -0.0215"/>
          <geom name="arm_link_1_bracket_collision" class="robot_touching_all" type="box"
            size="0.0331 0.0254 0.0246" pos="0.0368 0.0202 0.0316"/>

          <body name="arm_link_2" pos="0.033 0 0.019" euler="0 -1.1344640137963142 0" gravcomp="1">
            <joint name="joint2" class="arm_large" axis="0 1 0" range="0 2.7053"/>
            <inertial pos="0 0 0.0775" mass="1.318" diaginertia="0.00297 0.00297 0.000675"/>
            <geom name="arm_link_2_visual" class="visual" type="box" size="0.0373 0.0412 0.110"
              pos="0.0008 -0.0409 0.074"/>
            <geom name="arm_link_2_collision" class="robot_touching_all" type="box"
              size="0.0373 0.0412 0.110" pos="0.0008 -0.0409 0.074"/>

            <body name="arm_link_3" pos="0 0 0.155" euler="0 2.548180707911721 0" gravcomp="1">
              <joint name="joint3" class="arm_medium" axis="0 1 0" range="-5.1836 0"/>
              <inertial pos="0 0 0.0675" mass="0.821" diaginertia="0.00143 0.00143 0.00037"/>
              <geom name="arm_link_3_visual" class="visual" type="box" size="0.0296 0.0376 0.096"
                pos="0 0.037 0.0678"/>
              <geom name="arm_link_3_collision" class="robot_touching_all" type="box"
                size="0.0296 0.0376 0.096" pos="0 0.037 0.0678"/>

              <body name="arm_link_4" pos="0 0 0.135" euler="0 -1.7889624832941877 0" gravcomp="1">
                <joint name="joint4" class="arm_wrist" axis="0 1 0" range="0 3.5779"/>
                <inertial pos="0 0 0.055" mass="0.769" diaginertia="0.000926 0.000926 0.0003"/>
                <geom name="arm_link_4_visual" class="visual" type="box" size="0.0286 0.02465 0.02905"
                  pos="0 -0.02465 -0.00405"/>
                <geom name="arm_link_4_upper_visual" class="visual" type="box" size="0.0291 0.0494 0.0294"
                  pos="0 0 0.0544"/>
                <geom name="arm_link_4_collision" class="robot_touching_all" type="box"
                  size="0.0286 0.02465 0.02905" pos="0 -0.02465 -0.00405"/>
                <geom name="arm_link_4_upper_collision" class="robot_touching_all" type="box"
                  size="0.0291 0.0494 0.0294" pos="0 0 0.0544"/>

                <body name="arm_link_5" pos="-0.002 0 0.13" euler="0 0 2.923426497090502" gravcomp="1">
                  <joint name="joint5" class="arm_roll" axis="0 0 -1" range="0 5.8469"/>
                  <inertial pos="0 0 0" mass="0.587" diaginertia="0.000575 0.000265 0.000555"/>
                  <geom name="palm_visual" class="visual" type="box" size="0.0265 0.0482 0.0389"
                    pos="0.003 0 -0.0064" material="youbot_dark"/>
                  <geom name="palm_collision" class="robot_touching_all" type="box"
                    size="0.0265 0.0482 0.0389" pos="0.003 0 -0.0064"/>
                  <site name="tcp" pos="0 0 0.0564"/>

                  <body name="finger_left" pos="0.004 0.008 0.046" gravcomp="1">
                    <joint name="finger_left" class="finger" axis="0 1 0"/>
                    <inertial pos="0 0.0015 0.0104" mass="0.05" diaginertia="9.94e-6 9.25e-6 2.32e-6"/>
                    <geom name="finger_left_visual" class="visual" type="box" size="0.007 0.0095 0.0225"
                      pos="0 0.0015 0.0104" material="youbot_metal"/>
                    <geom name="finger_left_collision" class="collision_finger" size="0.007 0.0095 0.0225"
                      pos="0 0.0015 0.0104"/>
                  </body>

                  <body name="finger_right" pos="0.004 -0.008 0.046" gravcomp="1">
                    <joint name="finger_right" class="finger" axis="0 -1 0"/>
                    <inertial pos="0 -0.0015 0.0104" mass="0.05" diaginertia="9.94e-6 9.25e-6 2.32e-6"/>
                    <geom name="finger_right_visual" class="visual" type="box" size="0.007 0.0095 0.0225"
                      pos="0 -0.0015 0.0104" material="youbot_metal"/>
                    <geom name="finger_right_collision" class="collision_finger" size="0.007 0.0095 0.0225"
                      pos="0 -0.0015 0.0104"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <exclude body1="base_link" body2="arm_link_1"/>
    <exclude body1="arm_link_0" body2="arm_link_2"/>
    <exclude body1="finger_left" body2="finger_right"/>
  </contact>

  <actuator>
    <position name="base_x" joint="base_x" class="base_slide"/>
    <position name="base_y" joint="base_y" class="base_slide"/>
    <position name="base_yaw" joint="base_yaw" class="base_yaw"/>
    <position name="joint1" joint="joint1" class="arm_large"/>
    <position name="joint2" joint="joint2" class="arm_large"/>
    <position name="joint3" joint="joint3" class="arm_medium"/>
    <position name="joint4" joint="joint4" class="arm_wrist"/>
    <position name="joint5" joint="joint5" class="arm_roll"/>
    <position name="finger_left" joint="finger_left" class="finger"/>
    <position name="finger_right" joint="finger_right" class="finger"/>
    <motor name="joint1_ff" joint="joint1" ctrlrange="-9.5 9.5"/>
    <motor name="joint2_ff" joint="joint2" ctrlrange="-9.5 9.5"/>
    <motor name="joint3_ff" joint="joint3" ctrlrange="-6 6"/>
    <motor name="joint4_ff" joint="joint4" ctrlrange="-2 2"/>
    <motor name="joint5_ff" joint="joint5" ctrlrange="-1 1"/>
  </actuator>

  <keyframe>
    <key name="home"
      qpos="0 0 0 2.9671 0.2 -4.2 3.2 2.9234 0.0115 0.0115"
      ctrl="0 0 0 2.9671 0.2 -4.2 3.2 2.9234 0.0115 0.0115 0 0 0 0 0"/>
  </keyframe>
</mujoco>
