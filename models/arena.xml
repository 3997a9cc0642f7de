<!-- The bounded region V = (0, 1)^2 of the paper: a floor, four walls, a light and a top-down camera.
     Robots and source markers are attached to this scene in Python with MjSpec (masnet_mj/world.py). -->
<mujoco model="masnet_arena">
  <compiler angle="radian" autolimits="true"/>
  <!-- The physics step of every run; a scenario's control.timestep replaces it. -->
  <option timestep="0.004" integrator="implicitfast"/>

  <visual>
    <global offwidth="800" offheight="800"/>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.6 0.6 0.6"/>
  </visual>

  <default>
    <default class="wall">
      <default class="wall_visual">
        <geom type="box" contype="0" conaffinity="0" group="2" rgba="0.35 0.35 0.38 1"/>
      </default>
      <default class="wall_collision">
        <!-- Each wall collides as a plane whose normal points into the arena: a cheap analytic
             test against every hull, where a long box would pass the broad phase with all of
             them. Walls collide with robot hulls only (contype 0: never with each other). -->
        <geom type="plane" size="0.5 0.02 0.01" contype="0" conaffinity="1" condim="1" group="3"
          rgba="0 0 0 0"/>
      </default>
    </default>
  </default>

  <asset>
    <texture name="grid" type="2d" builtin="checker" width="512" height="512"
      rgb1="0.92 0.92 0.92" rgb2="0.86 0.86 0.86"/>
    <material name="grid" texture="grid" texrepeat="10 10"/>
  </asset>

  <worldbody>
    <light name="top" pos="0.5 0.5 2" dir="0 0 -1" directional="true"/>
    <!-- Visual only: robots move on slide joints, so nothing rests on the floor. -->
    <geom name="floor" type="plane" pos="0.5 0.5 0" size="0.5 0.5 0.01" material="grid"
      contype="0" conaffinity="0"/>
    <geom name="wall_west" class="wall_visual" pos="-0.01 0.5 0.02" size="0.01 0.52 0.02"/>
    <geom name="wall_east" class="wall_visual" pos="1.01 0.5 0.02" size="0.01 0.52 0.02"/>
    <geom name="wall_south" class="wall_visual" pos="0.5 -0.01 0.02" size="0.52 0.01 0.02"/>
    <geom name="wall_north" class="wall_visual" pos="0.5 1.01 0.02" size="0.52 0.01 0.02"/>
    <geom name="wall_west_collision" class="wall_collision" pos="0 0.5 0.02" zaxis="1 0 0"/>
    <geom name="wall_east_collision" class="wall_collision" pos="1 0.5 0.02" zaxis="-1 0 0"/>
    <geom name="wall_south_collision" class="wall_collision" pos="0.5 0 0.02" zaxis="0 1 0"/>
    <geom name="wall_north_collision" class="wall_collision" pos="0.5 1 0.02" zaxis="0 -1 0"/>
    <camera name="top_down" pos="0.5 0.5 1.45" xyaxes="1 0 0 0 1 0" fovy="45"/>
  </worldbody>
</mujoco>
