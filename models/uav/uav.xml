<!--
  A Qball-X4-class quadrotor for the UAV-WMR fire mission (thesis §3.5, §3.6.5): four rotors in an "x"
  on 0.2 m arms, each a thrust along the body z axis at its rotor's site with its drag torque about z,
  behind a first-order motor lag; a downward camera for fire detection; four feet to stand on a floor
  or on a carrier's landing pad. Hand-written (small and flat); parameters, units and sources:
  models/uav/README.md.
  Body frame origin = the centre of mass; x forward (between rotors 1 and 4), y left, z up (REP 103).
-->
<mujoco model="uav">
  <compiler angle="radian" autolimits="true"/>
  <!-- Same physics options as the QGV and the arenas, so the UAV attaches without an option conflict. -->
  <option timestep="0.001" integrator="implicitfast" cone="elliptic"/>

  <default>
    <default class="uav">
      <default class="uav_visual">
        <geom contype="0" conaffinity="0" group="2" density="0" rgba="0.20 0.22 0.25 1"/>
      </default>
      <!-- Feet and rotor discs collide with the floor, pads and robots; the inertial below carries the
           whole vehicle's mass, so the collision geoms have none. -->
      <default class="uav_collision">
        <geom group="3" contype="1" conaffinity="1" condim="3" density="0" friction="0.8 0.005 0.0001"
              solref="0.005 1" solimp="0.9 0.95 0.001"/>
        <default class="rotor_disc">
          <geom type="cylinder" size="0.127 0.004"/>
        </default>
      </default>
      <!-- Rotor: ctrl = commanded thrust [N], act = the thrust the motor has reached (first-order lag
           tau = 1/15 s); force = act along the site's z, torque = ±kappa·act about it (the rotor's drag
           reaction, opposite to its spin). -->
      <general dyntype="filter" dynprm="0.0667" gaintype="fixed" gainprm="1" biastype="none"
               ctrlrange="0 7" actlimited="true" actrange="0 7"/>
      <site group="5" size="0.01"/>
    </default>
  </default>

  <worldbody>
    <body name="body" pos="0 0 0.085" childclass="uav">
      <freejoint name="root"/>
      <!-- Whole-vehicle mass and principal inertia (README: Qball-X4 class), at the body origin. -->
      <inertial pos="0 0 0" mass="1.4" diaginertia="0.03 0.03 0.04"/>
      <site name="imu" pos="0 0 0"/>
      <geom name="hub" class="uav_visual" type="box" size="0.06 0.06 0.025"/>
      <geom name="arm_a" class="uav_visual" type="box" size="0.155 0.01 0.008" euler="0 0 0.785398"/>
      <geom name="arm_b" class="uav_visual" type="box" size="0.155 0.01 0.008" euler="0 0 -0.785398"/>
      <geom name="battery" class="uav_visual" type="box" size="0.05 0.025 0.015" pos="0 0 0.04"
            rgba="0.85 0.55 0.10 1"/>
      <geom name="camera_pod" class="uav_visual" type="sphere" size="0.02" pos="0.03 0 -0.03"/>
      <!-- Legs and feet: the feet are the contact points, 0.085 m below the centre of mass. -->
      <geom name="leg_fl" class="uav_visual" type="capsule" fromto="0.07 0.07 -0.02 0.09 0.09 -0.075" size="0.006"/>
      <geom name="leg_fr" class="uav_visual" type="capsule" fromto="0.07 -0.07 -0.02 0.09 -0.09 -0.075" size="0.006"/>
      <geom name="leg_rl" class="uav_visual" type="capsule" fromto="-0.07 0.07 -0.02 -0.09 0.09 -0.075" size="0.006"/>
      <geom name="leg_rr" class="uav_visual" type="capsule" fromto="-0.07 -0.07 -0.02 -0.09 -0.09 -0.075" size="0.006"/>
      <geom name="foot_fl" class="uav_collision" type="sphere" size="0.01" pos="0.09 0.09 -0.075"/>
      <geom name="foot_fr" class="uav_collision" type="sphere" size="0.01" pos="0.09 -0.09 -0.075"/>
      <geom name="foot_rl" class="uav_collision" type="sphere" size="0.01" pos="-0.09 0.09 -0.075"/>
      <geom name="foot_rr" class="uav_collision" type="sphere" size="0.01" pos="-0.09 -0.09 -0.075"/>
      <!-- Rotors on the arms' ends, 0.2 m from the centre: 1 front-right, 2 rear-right, 3 rear-left,
           4 front-left (seen from above). -->
      <geom name="rotor1" class="rotor_disc" pos="0.141421 -0.141421 0.02" rgba="0.6 0.6 0.65 0.35"/>
      <geom name="rotor2" class="rotor_disc" pos="-0.141421 -0.141421 0.02" rgba="0.6 0.6 0.65 0.35"/>
      <geom name="rotor3" class="rotor_disc" pos="-0.141421 0.141421 0.02" rgba="0.6 0.6 0.65 0.35"/>
      <geom name="rotor4" class="rotor_disc" pos="0.141421 0.141421 0.02" rgba="0.6 0.6 0.65 0.35"/>
      <site name="rotor1" pos="0.141421 -0.141421 0.02"/>
      <site name="rotor2" pos="-0.141421 -0.141421 0.02"/>
      <site name="rotor3" pos="-0.141421 0.141421 0.02"/>
      <site name="rotor4" pos="0.141421 0.141421 0.02"/>
      <!-- Downward camera: looks along the body's -z, image up = body +x. -->
      <camera name="down" pos="0.03 0 -0.05" xyaxes="0 -1 0 1 0 0" fovy="60"/>
    </body>
  </worldbody>

  <actuator>
    <!-- kappa = 0.016 m: rotors 1 and 3 spin counter-clockwise seen from above (reaction torque -z),
         2 and 4 clockwise (+z). -->
    <general name="rotor1" class="uav" site="rotor1" gear="0 0 1 0 0 -0.016"/>
    <general name="rotor2" class="uav" site="rotor2" gear="0 0 1 0 0 0.016"/>
    <general name="rotor3" class="uav" site="rotor3" gear="0 0 1 0 0 -0.016"/>
    <general name="rotor4" class="uav" site="rotor4" gear="0 0 1 0 0 0.016"/>
  </actuator>

  <sensor>
    <gyro name="gyro" site="imu"/>
    <accelerometer name="accelerometer" site="imu"/>
  </sensor>
</mujoco>
