<mujoco>
  <!-- The path-planning world: as world.xml without the cylinder, plus a grey block standing
       on the table in the middle of the 3-DoF arm's workspace (under its neutral reach), so
       that a straight move from one side of the workspace to the other runs into it.  The
       block is in geom group 2 so that line-of-sight tests can pick it out
       (cortexsim.robot.obstacles); contype/conaffinity as the table: the arm touches it. -->
  <worldbody>
    <light name="sun" directional="true" pos="0.4 0.3 3" dir="-0.2 -0.1 -1" diffuse="0.6 0.6 0.6"
           specular="0.1 0.1 0.1" castshadow="false"/>
    <geom name="floor" type="plane" pos="0 0 -0.75" size="3 3 0.1" material="floor" contype="2" conaffinity="1"/>

    <body name="table" pos="0.3 0 0">
      <geom name="table_top" type="box" pos="0 0 -0.02" size="0.6 0.5 0.02" material="table" contype="2" conaffinity="1"/>
      <geom type="box" pos=" 0.55  0.45 -0.39" size="0.03 0.03 0.35" material="table" contype="0" conaffinity="0"/>
      <geom type="box" pos=" 0.55 -0.45 -0.39" size="0.03 0.03 0.35" material="table" contype="0" conaffinity="0"/>
      <geom type="box" pos="-0.55  0.45 -0.39" size="0.03 0.03 0.35" material="table" contype="0" conaffinity="0"/>
      <geom type="box" pos="-0.55 -0.45 -0.39" size="0.03 0.03 0.35" material="table" contype="0" conaffinity="0"/>
    </body>

    <!-- The obstacle: 12 x 12 cm, 34 cm tall. -->
    <geom name="obstacle" type="box" pos="0.42 0 0.17" size="0.06 0.06 0.17" material="obstacle" group="2"
          contype="2" conaffinity="1" condim="3" friction="0.5 0.01 0.001"/>

    <body name="workspace_centre" pos="0.42 0 0.28"/>
    <camera name="cam_left" pos="0.62 0.95 0.72" fovy="45" mode="targetbody" target="workspace_centre"/>
    <camera name="cam_right" pos="1.25 -0.5 0.68" fovy="45" mode="targetbody" target="workspace_centre"/>
  </worldbody>
</mujoco>
