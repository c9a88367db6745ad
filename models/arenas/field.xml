<!-- Open field for the thesis's simulation scenarios (chapters 3-5), whose robots and obstacles range
     over tens of metres (e.g. ch3_sim5_fire starts at (17.5, -43) m): a flat 200 x 200 m floor, no walls.
     No robot: the scene builder attaches robots with MjSpec (see models/qgv/README.md). -->
<mujoco model="open field">
  <compiler angle="radian" autolimits="true"/>
  <!-- Same physics options as models/qgv/qgv.xml, so attaching a robot raises no option conflict. -->
  <option timestep="0.001" integrator="implicitfast" cone="elliptic"/>

  <statistic center="0 0 0.5" extent="10"/>

  <visual>
    <global azimuth="120" elevation="-35" offwidth="1280" offheight="720"/>
    <headlight diffuse="0.5 0.5 0.5" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <!-- Far clipping plane at 500 x extent = 5 km: the whole field stays visible from any camera. -->
    <map zfar="500"/>
  </visual>

  <asset>
    <texture name="field_floor" type="2d" builtin="checker" rgb1="0.45 0.55 0.40" rgb2="0.40 0.50 0.36"
             width="256" height="256" mark="edge" markrgb="0.32 0.40 0.28"/>
    <!-- texuniform: the checker scales with length; texrepeat 0.5 gives 2 m squares. -->
    <material name="field_floor" texture="field_floor" texrepeat="0.5 0.5" texuniform="true" reflectance="0"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0 0 50" dir="0.3 0.2 -1" directional="true" diffuse="0.7 0.7 0.7"/>
    <geom name="floor" type="plane" size="100 100 0.5" material="field_floor"/>
    <!-- Overview camera for videos: 12 m south of and 10 m above the origin, looking at the origin. -->
    <camera name="overview" pos="0 -12 10" xyaxes="1 0 0 0 0.640 0.768" fovy="50"/>
  </worldbody>
</mujoco>
