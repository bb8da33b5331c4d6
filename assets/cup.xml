<!--
  The cup (modelled by us): 0.09 m high, 0.08 m across, 325 g, with a weighted
  bottom. Attached with the name prefix `cup_`. Body frame at the centre of the cup's base. `sim/scene.py` sets the
  masses and sizes from `SceneSettings`; the numbers here are the defaults.
-->
<mujoco model="cup">
  <compiler angle="radian"/>
  <default>
    <default class="cup">
      <geom type="cylinder" contype="2" conaffinity="3" condim="4" group="3"
            friction="0.8 0.01 0.001" rgba="0.85 0.12 0.1 1"/>
      <default class="cup_visual">
        <geom contype="0" conaffinity="0" group="2" density="0"/>
      </default>
    </default>
  </default>
  <worldbody>
    <body name="link" childclass="cup">
      <freejoint name="free"/>
      <geom name="bottom" pos="0 0 0.01" size="0.04 0.01" mass="0.2"/>
      <geom name="wall" pos="0 0 0.055" size="0.04 0.035" mass="0.125"/>
      <geom name="visual" class="cup_visual" pos="0 0 0.045" size="0.04 0.045"/>
      <site name="grasp" pos="0 0 0.04" size="0.005" group="4"/>
    </body>
  </worldbody>
</mujoco>
