<!-- One QGV on a plain floor: the quickest way to look at or test the robot model.
     Load with  python -m mujoco.viewer --mjcf models/qgv/scene.xml  -->
<mujoco model="qgv scene">
  <include file="qgv.xml"/>

  <!-- Same physics options as qgv.xml and the arenas (1 ms step, implicitfast, elliptic cones). -->
  <option timestep="0.001" integrator="implicitfast" cone="elliptic"/>

  <statistic center="-0.1 0 0.2" extent="1.0"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="150" elevation="-25"/>
  </visual>

  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.55 0.57 0.60" rgb2="0.45 0.47 0.50"
             width="300" height="300" mark="edge" markrgb="0.3 0.3 0.3"/>
    <material name="floor" texture="grid" texrepeat="2 2" texuniform="true" reflectance="0"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0 0 3" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="5 5 0.05" material="floor"/>
  </worldbody>
</mujoco>
