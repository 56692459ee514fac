<mujoco>
  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.75 0.8 0.85" rgb2="0.35 0.38 0.42" width="32" height="32"/>
    <texture name="floor_tex" type="2d" builtin="checker" rgb1="0.55 0.55 0.55" rgb2="0.45 0.45 0.45" width="64" height="64"/>
    <material name="floor" texture="floor_tex" texrepeat="8 8" specular="0"/>
    <material name="table" rgba="0.72 0.62 0.48 1" specular="0.05"/>
    <material name="metal" rgba="0.62 0.64 0.68 1" specular="0.2" shininess="0.3"/>
    <material name="dark" rgba="0.18 0.18 0.2 1" specular="0.1"/>
    <!-- Rubbertuators are black rubber in a braid: drawn as dark capsules beside each link. -->
    <material name="rubber" rgba="0.1 0.1 0.1 1" specular="0"/>
    <material name="target" rgba="0.15 0.35 0.85 1" specular="0.1"/>
    <!-- The gripper's colour code (Fig. 9): saturated red, emissive and without a
         specular highlight, so that the thresholded blob is the whole silhouette. -->
    <material name="gripper_red" rgba="0.9 0.05 0.05 1" emission="0.6" specular="0" shininess="0"/>
  </asset>

  <default>
    <default class="arm">
      <!-- Arm geoms touch the table and the cylinder (contype 1 vs conaffinity 1)
           but not one another (conaffinity 2 vs contype 1). -->
      <geom contype="1" conaffinity="2" material="metal" condim="3" friction="0.8 0.01 0.001"/>
      <joint limited="true" armature="0.01"/>
    </default>
    <default class="muscle_visual">
      <geom type="capsule" contype="0" conaffinity="0" material="rubber" mass="0" group="1"/>
    </default>
  </default>
</mujoco>
