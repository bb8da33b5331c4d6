<!--
  The room of the testbed (modelled by us): floor, sky, lamp above the cup (its
  shadows are a depth cue for the operator), pick and place markers on the table.
  `sim/scene.py` attaches it to the TIAGo (from example-robot-data's URDF) with
  the name prefix `room_`, next to the gripper, table and cup, and places the
  markers and the lamp from `SceneSettings`.
-->
<mujoco model="room">
  <compiler angle="radian"/>
  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.6 0.7 0.8" rgb2="0.9 0.9 0.95"
             width="256" height="256"/>
    <texture name="floor" type="2d" builtin="checker" rgb1="0.55 0.55 0.52"
             rgb2="0.48 0.48 0.46" width="256" height="256" mark="edge" markrgb="0.4 0.4 0.4"/>
    <material name="floor" texture="floor" texrepeat="8 8" reflectance="0.05"/>
  </asset>
  <worldbody>
    <geom name="floor" type="plane" size="4 4 0.05" material="floor" contype="2" conaffinity="2"
          group="0"/>
    <light name="lamp" mode="fixed" type="spot" pos="0 0 1.6" dir="0 0 -1" cutoff="55"
           attenuation="1 0 0" diffuse="0.7 0.7 0.65" castshadow="true"/>
    <light name="room" type="directional" pos="-2 1 3" dir="0.5 -0.3 -1" diffuse="0.35 0.35 0.35"
           castshadow="false"/>
    <geom name="lamp_shade" type="cylinder" pos="0 0 1.65" size="0.09 0.05" rgba="0.9 0.9 0.8 1"
          contype="0" conaffinity="0" group="2"/>
    <geom name="pick_marker" type="cylinder" size="0.06 0.0005" rgba="0.1 0.6 0.1 1"
          contype="0" conaffinity="0" group="2"/>
    <geom name="place_marker" type="cylinder" size="0.06 0.0005" rgba="0.1 0.3 0.8 1"
          contype="0" conaffinity="0" group="2"/>
  </worldbody>
</mujoco>
