<mujoco>
  <worldbody>
    <light name="sun" directional="true" pos="0.4 0.3 3" dir="-0.2 -0.1 -1" diffuse="0.6 0.6 0.6"
           specular="0.1 0.1 0.1" castshadow="false"/>
    <geom name="floor" type="plane" pos="0 0 -0.75" size="3 3 0.1" material="floor" contype="2" conaffinity="1"/>

    <!-- Table: 1.2 m x 1.0 m, top at z = 0; the arm stands on its back edge. -->
    <body name="table" pos="0.3 0 0">
      <geom name="table_top" type="box" pos="0 0 -0.02" size="0.6 0.5 0.02" material="table" contype="2" conaffinity="1"/>
      <geom type="box" pos=" 0.55  0.45 -0.39" size="0.03 0.03 0.35" material="table" contype="0" conaffinity="0"/>
      <geom type="box" pos=" 0.55 -0.45 -0.39" size="0.03 0.03 0.35" material="table" contype="0" conaffinity="0"/>
      <geom type="box" pos="-0.55  0.45 -0.39" size="0.03 0.03 0.35" material="table" contype="0" conaffinity="0"/>
      <geom type="box" pos="-0.55 -0.45 -0.39" size="0.03 0.03 0.35" material="table" contype="0" conaffinity="0"/>
    </body>

    <!-- The object to grasp: a 0.25 kg cylinder, 4 cm across, 12 cm tall. -->
    <body name="cylinder" pos="0.55 -0.12 0.06">
      <freejoint name="cylinder_free"/>
      <geom name="cylinder" type="cylinder" size="0.02 0.06" mass="0.25" material="target"
            contype="3" conaffinity="3" condim="4" friction="1 0.01 0.001"/>
    </body>

    <!-- Point the two stereo cameras look at (centre of the workspace). -->
    <body name="workspace_centre" pos="0.42 0 0.28"/>

    <!-- Two colour cameras on opposite sides of the workspace, about 1 m away,
         as the stereo pair of Fig. 8.  Fixed: their target body never moves. -->
    <camera name="cam_left" pos="0.62 0.95 0.72" fovy="45" mode="targetbody" target="workspace_centre"/>
    <camera name="cam_right" pos="1.25 -0.5 0.68" fovy="45" mode="targetbody" target="workspace_centre"/>
  </worldbody>
</mujoco>
