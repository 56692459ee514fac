<mujoco>
  <!-- The grasping world: as world.xml, but the object is a blue bar lying on the
       table (4 x 4 x 12 cm, 0.2 kg), whose position and yaw the grasp experiments set
       through its free joint.  A square bar rather than a lying cylinder so that it
       cannot roll away when a finger touches it first. -->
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

    <!-- Long axis along the body's x; resting on the table: centre at z = 0.02. -->
    <body name="bar" pos="0.45 0 0.02">
      <freejoint name="bar_free"/>
      <geom name="bar" type="box" size="0.06 0.02 0.02" mass="0.2" material="target"
            contype="3" conaffinity="3" condim="4" friction="1 0.01 0.001"/>
    </body>

    <body name="workspace_centre" pos="0.42 0 0.28"/>
    <camera name="cam_left" pos="0.62 0.95 0.72" fovy="45" mode="targetbody" target="workspace_centre"/>
    <camera name="cam_right" pos="1.25 -0.5 0.68" fovy="45" mode="targetbody" target="workspace_centre"/>
  </worldbody>
</mujoco>
