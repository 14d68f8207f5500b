<!-- SkyGrip indoor vertical farm: a 6 x 6 x 3 m room with textured floor, walls and ceiling,
     vertical-farm racks along two walls, lights, and the materials the sunflowers use.
     Collision bits: room contype=2 conaffinity=1 (collides with robot and flowers only).
     Render group 0 = room. Racks carry yellow tags and leaves: colour distractors for perception. -->
<mujoco model="farm">
  <compiler angle="radian"/>
  <!-- Fixed extent: the compiled positions of hidden bodies must not stretch the clip planes. -->
  <statistic extent="5" center="0 0 1.5"/>
  <visual>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.45 0.45 0.45" specular="0.05 0.05 0.05"/>
    <!-- Clip planes scale with the extent below: near 0.02 m (under the camera's 0.1 m
         minimum range, so close flowers are drawn), far 50 m. -->
    <map znear="0.004" zfar="10"/>
    <quality shadowsize="512"/>
  </visual>
  <asset>
    <texture name="floor" type="2d" builtin="checker" rgb1="0.42 0.4 0.37" rgb2="0.33 0.31 0.29" mark="random" random="0.15" markrgb="0.55 0.55 0.5" width="256" height="256"/>
    <material name="floor" texture="floor" texrepeat="8 8" reflectance="0.05"/>
    <texture name="wall" type="2d" builtin="gradient" rgb1="0.85 0.86 0.88" rgb2="0.62 0.64 0.68" mark="random" random="0.05" markrgb="0.5 0.5 0.5" width="128" height="128"/>
    <material name="wall" texture="wall" texrepeat="3 2"/>
    <texture name="rack" type="2d" builtin="checker" rgb1="0.7 0.72 0.74" rgb2="0.6 0.62 0.64" width="64" height="64"/>
    <material name="rack" texture="rack" texrepeat="6 2" specular="0.5"/>
    <texture name="foliage" type="2d" builtin="flat" rgb1="0.18 0.45 0.16" mark="random" random="0.35" markrgb="0.35 0.6 0.2" width="64" height="64"/>
    <material name="foliage" texture="foliage" texrepeat="2 2"/>
    <material name="tag" rgba="0.95 0.8 0.1 1"/>
    <material name="yellow_leaf" rgba="0.85 0.78 0.2 1"/>
    <material name="pot" rgba="0.45 0.25 0.15 1"/>
    <texture name="pedestal" type="2d" builtin="checker" rgb1="0.3 0.3 0.32" rgb2="0.25 0.25 0.27" width="32" height="32"/>
    <material name="pedestal" texture="pedestal" texrepeat="2 2"/>
    <material name="stem" rgba="0.25 0.5 0.15 1"/>
    <texture name="petal" type="2d" builtin="gradient" rgb1="1.0 0.85 0.05" rgb2="0.95 0.65 0.0" width="32" height="32"/>
    <material name="petal" texture="petal" rgba="1 1 1 1" specular="0.1"/>
    <texture name="disc" type="2d" builtin="checker" rgb1="0.28 0.16 0.06" rgb2="0.2 0.1 0.04" mark="random" random="0.3" markrgb="0.4 0.25 0.08" width="64" height="64"/>
    <material name="disc" texture="disc" texrepeat="6 6" specular="0.05"/>
    <material name="sepal" rgba="0.2 0.42 0.12 1"/>
    <!-- The mission's benches, home pad and closed buds (green: no target). -->
    <texture name="bench" type="2d" builtin="checker" rgb1="0.55 0.5 0.44" rgb2="0.5 0.45 0.4" width="64" height="64"/>
    <material name="bench" texture="bench" texrepeat="12 3"/>
    <material name="bench_top" rgba="0.32 0.26 0.2 1"/>
    <material name="pad" rgba="0.15 0.35 0.75 1"/>
    <material name="bud_petal" rgba="0.3 0.55 0.2 1"/>
    <material name="bud_disc" rgba="0.22 0.4 0.14 1"/>
  </asset>
  <default>
    <default class="room">
      <geom contype="2" conaffinity="1" group="0" condim="3"/>
    </default>
  </default>
  <worldbody>
    <light name="key" pos="1.0 -1.0 2.9" dir="-0.2 0.2 -1" diffuse="0.55 0.55 0.5" specular="0.1 0.1 0.1" castshadow="false"/>
    <light name="fill" pos="-1.5 1.5 2.9" dir="0.3 -0.3 -1" diffuse="0.35 0.35 0.38" specular="0 0 0" castshadow="false"/>
    <geom name="floor" class="room" type="plane" size="3 3 0.05" material="floor"/>
    <geom name="ceiling" class="room" type="box" pos="0 0 3.05" size="3 3 0.05" material="wall"/>
    <geom name="wall_px" class="room" type="box" pos="3.05 0 1.5" size="0.05 3 1.5" material="wall"/>
    <geom name="wall_nx" class="room" type="box" pos="-3.05 0 1.5" size="0.05 3 1.5" material="wall"/>
    <geom name="wall_py" class="room" type="box" pos="0 3.05 1.5" size="3 0.05 1.5" material="wall"/>
    <geom name="wall_ny" class="room" type="box" pos="0 -3.05 1.5" size="3 0.05 1.5" material="wall"/>
    <!-- Vertical-farm racks: four shelves each along the +y and -y walls. -->
    <body name="rack_py" pos="0 2.75 0" childclass="room">
      <geom name="rack_py_post_l" type="box" pos="-2.0 0 1.2" size="0.025 0.2 1.2" material="rack"/>
      <geom name="rack_py_post_r" type="box" pos="2.0 0 1.2" size="0.025 0.2 1.2" material="rack"/>
      <geom name="rack_py_shelf0" type="box" pos="0 0 0.35" size="2.0 0.2 0.015" material="rack"/>
      <geom name="rack_py_shelf1" type="box" pos="0 0 0.95" size="2.0 0.2 0.015" material="rack"/>
      <geom name="rack_py_shelf2" type="box" pos="0 0 1.55" size="2.0 0.2 0.015" material="rack"/>
      <geom name="rack_py_shelf3" type="box" pos="0 0 2.15" size="2.0 0.2 0.015" material="rack"/>
      <geom name="rack_py_crop0" type="box" pos="0 0 0.45" size="1.9 0.16 0.09" material="foliage"/>
      <geom name="rack_py_crop1" type="box" pos="0 0 1.05" size="1.9 0.16 0.09" material="foliage"/>
      <geom name="rack_py_crop2" type="box" pos="0 0 1.65" size="1.9 0.16 0.09" material="foliage"/>
      <geom name="rack_py_tag0" type="box" pos="-1.2 -0.21 0.33" size="0.04 0.004 0.025" material="tag"/>
      <geom name="rack_py_tag1" type="box" pos="0.7 -0.21 0.93" size="0.04 0.004 0.025" material="tag"/>
      <geom name="rack_py_leaf0" type="ellipsoid" pos="1.3 -0.17 1.6" size="0.06 0.02 0.035" material="yellow_leaf"/>
    </body>
    <body name="rack_ny" pos="0 -2.75 0" childclass="room">
      <geom name="rack_ny_post_l" type="box" pos="-2.0 0 1.2" size="0.025 0.2 1.2" material="rack"/>
      <geom name="rack_ny_post_r" type="box" pos="2.0 0 1.2" size="0.025 0.2 1.2" material="rack"/>
      <geom name="rack_ny_shelf0" type="box" pos="0 0 0.35" size="2.0 0.2 0.015" material="rack"/>
      <geom name="rack_ny_shelf1" type="box" pos="0 0 0.95" size="2.0 0.2 0.015" material="rack"/>
      <geom name="rack_ny_shelf2" type="box" pos="0 0 1.55" size="2.0 0.2 0.015" material="rack"/>
      <geom name="rack_ny_shelf3" type="box" pos="0 0 2.15" size="2.0 0.2 0.015" material="rack"/>
      <geom name="rack_ny_crop0" type="box" pos="0 0 0.45" size="1.9 0.16 0.09" material="foliage"/>
      <geom name="rack_ny_crop1" type="box" pos="0 0 1.05" size="1.9 0.16 0.09" material="foliage"/>
      <geom name="rack_ny_crop2" type="box" pos="0 0 1.65" size="1.9 0.16 0.09" material="foliage"/>
      <geom name="rack_ny_tag0" type="box" pos="1.1 0.21 0.33" size="0.04 0.004 0.025" material="tag"/>
      <geom name="rack_ny_tag1" type="box" pos="-0.5 0.21 1.53" size="0.04 0.004 0.025" material="tag"/>
      <geom name="rack_ny_leaf0" type="ellipsoid" pos="-1.4 0.17 1.0" size="0.06 0.02 0.035" material="yellow_leaf"/>
    </body>
  </worldbody>
</mujoco>
