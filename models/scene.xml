<!-- The arena with one robot and one source marker, for MuJoCo's own viewer:
       python -m mujoco.viewer --mjcf=models/scene.xml
     The simulation builds its scenes in Python instead (masnet_mj/world.py), attaching one copy
     of robot.xml and source.xml per robot and source to arena.xml with MjSpec. -->
<mujoco model="masnet_scene">
  <include file="arena.xml"/>
  <include file="robot.xml"/>
  <include file="source.xml"/>
</mujoco>
