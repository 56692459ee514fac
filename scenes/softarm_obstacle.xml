<!--
  The SoftArm of softarm.xml in the path-planning world (softarm/world_obstacle.xml): a
  block stands on the table in the middle of the workspace.  Used by
  scenes/softarm_3dof_obstacle.toml and figures/fig_path_planning.py.
-->
<mujoco model="softarm_obstacle">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast" gravity="0 0 -9.81" impratio="10" cone="elliptic"/>

  <visual>
    <global offwidth="640" offheight="480"/>
    <!-- No shadow map and a single light keep software (llvmpipe/OSMesa) rendering fast. -->
    <quality shadowsize="0" offsamples="4"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.35 0.35 0.35" specular="0 0 0"/>
    <map znear="0.05" zfar="20"/>
  </visual>

  <include file="softarm/assets.xml"/>
  <asset>
    <material name="obstacle" rgba="0.55 0.58 0.52 1" specular="0.05"/>
  </asset>
  <include file="softarm/world_obstacle.xml"/>
  <include file="softarm/arm.xml"/>
  <include file="softarm/muscles.xml"/>
</mujoco>
