<!-- The NAV Lab at Concordia (thesis §2.7): a 6 x 6 m floor inside low boundary walls, watched by 24
     OptiTrack V100:R2 cameras (thesis §2.7.3) on a ring under the ceiling. No robot: the scene builder
     attaches robots with MjSpec (see models/qgv/README.md). -->
<mujoco model="optitrack lab">
  <compiler angle="radian" autolimits="true"/>
  <!-- Same physics options as models/qgv/qgv.xml, so attaching a robot raises no option conflict. -->
  <option timestep="0.001" integrator="implicitfast" cone="elliptic"/>

  <statistic center="0 0 0.5" extent="4"/>

  <visual>
    <global azimuth="120" elevation="-35" offwidth="1280" offheight="720"/>
    <headlight diffuse="0.5 0.5 0.5" ambient="0.3 0.3 0.3" specular="0 0 0"/>
  </visual>

  <asset>
    <texture name="lab_floor" type="2d" builtin="checker" rgb1="0.62 0.63 0.62" rgb2="0.52 0.53 0.52"
             width="256" height="256" mark="edge" markrgb="0.4 0.4 0.4"/>
    <!-- texuniform: the checker scales with length; texrepeat 1 gives 1 m squares (a metre grid). -->
    <material name="lab_floor" texture="lab_floor" texrepeat="1 1" texuniform="true" reflectance="0"/>
    <material name="lab_wall" rgba="0.85 0.85 0.80 1"/>
  </asset>

  <worldbody>
    <light name="ceiling" pos="0 0 3.5" dir="0 0 -1" directional="true" diffuse="0.6 0.6 0.6"/>
    <geom name="floor" type="plane" size="3 3 0.05" material="lab_floor"/>
    <!-- Low boundary walls (0.10 m high, 0.05 m thick) just outside the 6 x 6 m floor. Each sits in its
         own static body so the broadphase culls it by body bounding box (0.6 us/step cheaper per robot
         than four world geoms). -->
    <body name="wall_east" pos="3.025 0 0.05">
      <geom name="wall_east" type="box" size="0.025 3.05 0.05" material="lab_wall"/>
    </body>
    <body name="wall_west" pos="-3.025 0 0.05">
      <geom name="wall_west" type="box" size="0.025 3.05 0.05" material="lab_wall"/>
    </body>
    <body name="wall_north" pos="0 3.025 0.05">
      <geom name="wall_north" type="box" size="3.0 0.025 0.05" material="lab_wall"/>
    </body>
    <body name="wall_south" pos="0 -3.025 0.05">
      <geom name="wall_south" type="box" size="3.0 0.025 0.05" material="lab_wall"/>
    </body>

    <!-- 24 OptiTrack cameras every 15 deg on a ring of radius 3 m, 3 m above the floor, each pointed at
         the floor centre (camera -z axis along (-3, 0, -3) before the ring rotation).
         fovy 35 deg: vertical field of view of a V100:R2 with its standard lens (assumption);
         resolution 640 x 480: thesis §2.7.3 (it also makes MuJoCo draw each camera's frustum when the
         camera visualisation flag is on; no housing geoms, they would cost 0.3 us/step).
         Names optitrack_cam_00 ... optitrack_cam_23. -->
    <replicate count="24" euler="0 0 0.2617993877991494" sep="_">
      <camera name="optitrack_cam" pos="3 0 3" xyaxes="0 1 0 -1 0 1" fovy="35" resolution="640 480"/>
    </replicate>

    <!-- Overview camera for videos: above the south-west corner, looking at the floor centre. -->
    <camera name="overview" pos="-4.5 -4.5 4.5" xyaxes="1 -1 0 0.408 0.408 0.816" fovy="50"/>
  </worldbody>
</mujoco>
