<!-- One planar MAS-net actuator: a cylinder hull on two slide joints, driven by two force motors. -->
<mujoco model="masnet_robot">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="robot">
      <joint type="slide" damping="0.01" armature="0" limited="true" range="0.02 0.98"/>
      <motor ctrlrange="-0.2 0.2" gear="1"/>
      <default class="visual">
        <geom type="cylinder" contype="0" conaffinity="0" group="2" rgba="0.15 0.45 0.85 1"/>
      </default>
      <default class="collision">
        <!-- Hulls collide with each other (bit 1) and with the walls; frictionless so that pushes
             between robots stay planar and do not stick. All hulls share one height, so a
             sphere of the hull radius touches exactly where the cylinder does, with an analytic
             sphere-sphere / sphere-plane test instead of a general convex one. -->
        <geom type="sphere" contype="1" conaffinity="1" condim="1" group="3"/>
      </default>
    </default>
  </default>

  <worldbody>
    <!-- qpos of slide_x / slide_y is the world position of the hull centre [m]; the joint range
         is the unit-square arena shrunk by the hull radius. -->
    <body name="base" pos="0 0 0.01" childclass="robot">
      <joint name="slide_x" axis="1 0 0"/>
      <joint name="slide_y" axis="0 1 0"/>
      <geom name="hull" class="collision" size="0.02" mass="0.1"/>
      <geom name="hull_visual" class="visual" size="0.02 0.01" mass="0"/>
      <geom name="heading_visual" class="visual" type="box" size="0.004 0.004 0.0105" pos="0.012 0 0"
        rgba="0.95 0.95 0.95 1" mass="0"/>
      <site name="center" pos="0 0 0" size="0.005" rgba="1 1 1 1"/>
    </body>
  </worldbody>

  <actuator>
    <motor name="force_x" joint="slide_x" class="robot"/>
    <motor name="force_y" joint="slide_y" class="robot"/>
  </actuator>

  <keyframe>
    <!-- At rest in the middle of the arena: qpos 0 is outside the joint range. -->
    <key name="home" qpos="0.5 0.5"/>
  </keyframe>
</mujoco>
