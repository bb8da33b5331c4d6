<!--
  Two-finger parallel gripper for the TIAGo's `arm_tool_link` (modelled by us).

  The builder attaches it with the name prefix `gripper_`. Frame of `gripper_link` = frame of `arm_tool_link`: x is the approach direction,
  fingers move along ±y, z is up when the arm holds the gripper level.
  `gripper_grasp_link` (the TCP) lies between the finger pads at x = 0.12 m; the
  same offset is `itcm.robot.RobotSettings.tcp_offset`, and a test checks both agree.
  Each finger joint is the distance [m] from the TCP plane to its pad's inner face.
-->
<mujoco model="parallel_gripper">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="gripper">
      <geom type="box" contype="1" conaffinity="0" group="3" friction="1.0 0.01 0.001"/>
      <joint type="slide" range="0 0.05" damping="4" armature="0.05"/>
      <default class="gripper_visual">
        <geom contype="0" conaffinity="0" group="2" density="0" rgba="0.22 0.22 0.24 1"/>
      </default>
      <default class="pad">
        <geom size="0.028 0.004 0.014" friction="1.5 0.02 0.002" condim="4" priority="1"
              solref="0.004 1" solimp="0.95 0.99 0.001" rgba="0.08 0.08 0.08 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="link" childclass="gripper">
      <inertial pos="0.045 0 0" mass="0.45" diaginertia="0.0006 0.0004 0.0006"/>
      <geom name="palm" pos="0.0475 0 0" size="0.0225 0.045 0.025"/>
      <geom name="palm_visual" class="gripper_visual" pos="0.0475 0 0" size="0.0225 0.045 0.025"/>
      <site name="grasp_link" pos="0.12 0 0" size="0.005" rgba="1 0.5 0 1" group="4"/>
      <body name="left_finger_link" pos="0 0 0">
        <inertial pos="0.11 0.01 0" mass="0.05" diaginertia="2e-5 2e-5 1e-5"/>
        <joint name="left_finger_joint" axis="0 1 0"/>
        <geom name="left_finger" pos="0.11 0.011 0" size="0.04 0.003 0.014"/>
        <geom name="left_finger_visual" class="gripper_visual" pos="0.11 0.011 0"
              size="0.04 0.003 0.014"/>
        <geom name="left_pad" class="pad" pos="0.12 0.004 0"/>
      </body>
      <body name="right_finger_link" pos="0 0 0">
        <inertial pos="0.11 -0.01 0" mass="0.05" diaginertia="2e-5 2e-5 1e-5"/>
        <joint name="right_finger_joint" axis="0 -1 0"/>
        <geom name="right_finger" pos="0.11 -0.011 0" size="0.04 0.003 0.014"/>
        <geom name="right_finger_visual" class="gripper_visual" pos="0.11 -0.011 0"
              size="0.04 0.003 0.014"/>
        <geom name="right_pad" class="pad" pos="0.12 -0.004 0"/>
      </body>
    </body>
  </worldbody>

  <contact>
    <exclude body1="link" body2="left_finger_link"/>
    <exclude body1="link" body2="right_finger_link"/>
  </contact>

  <tendon>
    <fixed name="split">
      <joint joint="left_finger_joint" coef="0.5"/>
      <joint joint="right_finger_joint" coef="0.5"/>
    </fixed>
  </tendon>

  <equality>
    <joint joint1="left_finger_joint" joint2="right_finger_joint"
           solref="0.005 1" solimp="0.95 0.99 0.001"/>
  </equality>

  <actuator>
    <!-- ctrl: opening of each finger [m]; 0 closes the gripper. -->
    <position name="fingers" tendon="split" kp="400" dampratio="1"
              ctrlrange="0 0.05" forcerange="-40 40"/>
  </actuator>
</mujoco>
