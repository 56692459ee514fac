<!--
  The SoftArm of softarm.xml in the grasping world (softarm/world_grasp.xml): a blue
  bar lies on the table instead of the standing cylinder.  Used by
  scenes/softarm_grasp.toml and figures/fig_grasp_learned.py.
-->
<mujoco model="softarm_grasp">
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
  <include file="softarm/world_grasp.xml"/>
  <include file="softarm/arm.xml"/>
  <include file="softarm/muscles.xml"/>
</mujoco>
