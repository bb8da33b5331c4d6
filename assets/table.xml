<!--
  Table of the pick-and-place task (modelled by us). The builder in `sim/scene.py`
  sets the sizes from `SceneSettings` (height, width, depth, legs); the numbers here
  are the defaults. Attached with the name prefix `table_`. Body frame: centre of the table top's upper face projected on
  the floor; x away from the robot, y to its left. The front-left leg is widened so
  a 2-D laser scan tells left from right.
-->
<mujoco model="table">
  <compiler angle="radian"/>
  <default>
    <default class="table">
      <geom type="box" contype="2" conaffinity="3" group="3" friction="0.6 0.005 0.0001"/>
      <default class="table_visual">
        <geom contype="0" conaffinity="0" group="2" density="0" material="wood"/>
      </default>
    </default>
  </default>
  <asset>
    <texture name="wood" type="2d" builtin="flat" rgb1="0.62 0.47 0.32" width="64" height="64"/>
    <material name="wood" texture="wood" rgba="1 1 1 1" specular="0.1"/>
  </asset>
  <worldbody>
    <body name="link" childclass="table">
      <geom name="top" pos="0 0 0.355" size="0.25 0.3775 0.015" mass="8"/>
      <geom name="top_visual" class="table_visual" pos="0 0 0.355"
            size="0.25 0.3775 0.015"/>
      <geom name="leg_front_left" pos="-0.22 0.3175 0.17" size="0.02 0.06 0.17"/>
      <geom name="leg_front_left_visual" class="table_visual" pos="-0.22 0.3175 0.17"
            size="0.02 0.06 0.17"/>
      <geom name="leg_front_right" pos="-0.22 -0.3575 0.17" size="0.02 0.02 0.17"/>
      <geom name="leg_front_right_visual" class="table_visual" pos="-0.22 -0.3575 0.17"
            size="0.02 0.02 0.17"/>
      <geom name="leg_back_left" pos="0.22 0.3575 0.17" size="0.02 0.02 0.17"/>
      <geom name="leg_back_left_visual" class="table_visual" pos="0.22 0.3575 0.17"
            size="0.02 0.02 0.17"/>
      <geom name="leg_back_right" pos="0.22 -0.3575 0.17" size="0.02 0.02 0.17"/>
      <geom name="leg_back_right_visual" class="table_visual" pos="0.22 -0.3575 0.17"
            size="0.02 0.02 0.17"/>
    </body>
  </worldbody>
</mujoco>
