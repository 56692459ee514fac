<!--
  SoftArm after Schulten & Zeller, "Topology Representing Maps and Brain
  Function", section "Visuo-Motor Control in Robotics" (Figs. 6-9), and
  Hesselroth et al. (1994): a pneumatic arm with four joints and five degrees
  of freedom (two-axis shoulder, elbow, wrist, gripper rotation), every DoF
  driven by an agonist-antagonist pair of McKibben muscles ("rubbertuators")
  on a sprocket.  A red marker ball on the gripper is what the two cameras track.

  Frame: x forward (towards the workspace), y left, z up; the table top is z = 0.
  Units: SI, angles in radians.  The muscle section is generated from
  scenes/softarm.toml (see robot/scene.py); robot.arm.SoftArm re-applies the
  preset it is given, so edit the preset, not softarm/muscles.xml.
-->
<mujoco model="softarm">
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
  <include file="softarm/world.xml"/>
  <include file="softarm/arm.xml"/>
  <include file="softarm/muscles.xml"/>
</mujoco>
