<mujoco>
  <!--
    Kinematic chain.  Masses: aluminium links as on the Bridgestone SoftArm,
    3.1 kg moving in all.  Joint ranges keep every muscle between its full
    extension (braid length b) and its maximal contraction (b/sqrt 3).
    Damping (rubber + valves) is set near critical at 3 bar mean pressure.
  -->
  <worldbody>
    <body name="base" pos="0 0 0" childclass="arm">
      <geom name="pedestal" type="cylinder" pos="0 0 0.15" size="0.07 0.15" material="dark" mass="4"/>
      <body name="shoulder" pos="0 0 0.35">
        <joint name="shoulder_yaw" type="hinge" axis="0 0 1" range="-1.4 1.4" damping="4.0"/>
        <geom name="shoulder_housing" type="cylinder" pos="0 0 -0.03" size="0.06 0.03" material="dark" mass="0.8"/>
        <body name="upper_arm" pos="0 0 0">
          <joint name="shoulder_pitch" type="hinge" axis="0 1 0" range="-0.4 1.9" damping="4.0"/>
          <geom name="upper_arm" type="capsule" fromto="0 0 0 0 0 0.30" size="0.035" mass="1.0"/>
          <geom class="muscle_visual" fromto=" 0.05 0 0.04  0.05 0 0.26" size="0.018"/>
          <geom class="muscle_visual" fromto="-0.05 0 0.04 -0.05 0 0.26" size="0.018"/>
          <body name="forearm" pos="0 0 0.30">
            <joint name="elbow" type="hinge" axis="0 1 0" range="0.0 2.5" damping="1.2"/>
            <geom name="forearm" type="capsule" fromto="0 0 0 0 0 0.28" size="0.028" mass="0.6"/>
            <geom class="muscle_visual" fromto=" 0.04 0 0.04  0.04 0 0.24" size="0.014"/>
            <geom class="muscle_visual" fromto="-0.04 0 0.04 -0.04 0 0.24" size="0.014"/>
            <body name="hand" pos="0 0 0.28">
              <joint name="wrist" type="hinge" axis="0 1 0" range="-1.0 1.9" damping="0.12"/>
              <geom name="hand" type="capsule" fromto="0 0 0 0 0 0.05" size="0.013" mass="0.15"/>
              <body name="gripper" pos="0 0 0.05">
                <joint name="gripper_roll" type="hinge" axis="0 0 1" range="-1.8 1.8" damping="0.04" armature="0.0005"/>
                <!-- The red marker ball is the gripper's palm; the bar and the two
                     fingers sit beyond it, so they hide it only when the camera
                     looks straight along the gripper's axis. -->
                <geom name="gripper_marker" type="sphere" pos="0 0 0.035" size="0.022" material="gripper_red" mass="0.05"/>
                <site name="gripper_site" pos="0 0 0.035" size="0.005" rgba="1 1 1 0"/>
                <geom name="finger_bar" type="box" pos="0 0 0.063" size="0.03 0.006 0.004" mass="0.04"/>
                <!-- Two fingers on slide joints (positive = opening; 0 = a 44 mm gap
                     between the inner faces).  Each is a position servo: a joint spring
                     whose reference robot.arm.SoftArm.grip() moves (no actuator, so the
                     muscle actuators stay the model's only ones). -->
                <body name="finger_left" pos=" 0.026 0 0.09">
                  <joint name="finger_left" type="slide" axis="1 0 0" range="-0.012 0.010" solreflimit="0.004 1" solimplimit="0.95 0.99 0.001" stiffness="600" damping="4" armature="0.01"/>
                  <geom name="finger_left" type="box" size="0.004 0.008 0.025" mass="0.03" condim="4" friction="2 0.02 0.002" solref="0.004 1" solimp="0.95 0.99 0.001"/>
                </body>
                <body name="finger_right" pos="-0.026 0 0.09">
                  <joint name="finger_right" type="slide" axis="-1 0 0" range="-0.012 0.010" solreflimit="0.004 1" solimplimit="0.95 0.99 0.001" stiffness="600" damping="4" armature="0.01"/>
                  <geom name="finger_right" type="box" size="0.004 0.008 0.025" mass="0.03" condim="4" friction="2 0.02 0.002" solref="0.004 1" solimp="0.95 0.99 0.001"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
