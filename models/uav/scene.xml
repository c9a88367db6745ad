<!-- One UAV on a plain floor: the quickest way to look at or test the quadrotor model.
     Load with  python -m mujoco.viewer --mjcf models/uav/scene.xml  -->
<mujoco model="uav scene">
  <include file="uav.xml"/>
  <option timestep="0.001" integrator="implicitfast" cone="elliptic"/>
  <statistic center="0 0 0.3" extent="1.0"/>
  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.55 0.57 0.60" rgb2="0.45 0.47 0.50"
             width="300" height="300" mark="edge" markrgb="0.3 0.3 0.3"/>
    <material name="floor" texture="grid" texrepeat="2 2" texuniform="true" reflectance="0"/>
  </asset>
  <worldbody>
    <light name="sun" pos="0 0 5" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="20 20 0.05" material="floor"/>
  </worldbody>
  <keyframe>
    <!-- standing on its feet, rotors at rest -->
    <key name="standing" qpos="0 0 0.085 1 0 0 0" act="0 0 0 0"/>
  </keyframe>
</mujoco>
