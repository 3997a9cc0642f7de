<!-- The marker of one pollution source: a mocap body the simulation moves, seen but never touched. -->
<mujoco model="masnet_source">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="source">
      <default class="source_visual">
        <!-- Visual only (contype 0, conaffinity 0): a marker never takes part in contacts, so
             adding sources leaves the physics of the robots unchanged. -->
        <geom type="sphere" contype="0" conaffinity="0" group="2" rgba="0.9 0.2 0.1 0.9"/>
      </default>
    </default>
  </default>

  <worldbody>
    <!-- A mocap body: the simulation sets its position (mocap_pos) and physics never moves it.
         Its height puts it above the robot hulls (top at 0.02 m) so it stays visible. -->
    <body name="marker" mocap="true" pos="0.5 0.5 0.03" childclass="source">
      <geom name="marker_visual" class="source_visual" size="0.015"/>
    </body>
  </worldbody>
</mujoco>
