id: scale_100
description: One hundred QGVs in twenty five-robot V formations sharing the field, each robot with its own estimator, LMPC and lab chain (issue 17's scale scenario; not an experiment of the thesis)
notes: >-
  Twenty formations of the thesis's leader–follower scheme (eqs. 3.36–3.39) side by side: formation g's
  leader tracks its own 4 m circle at 0.075 rad/s (0.3 m/s; the outer followers need 0.42 m/s of their
  0.5) round a centre on a 5 × 4 grid 20 m apart, starting at phase 2πg/20; its four followers hold a V
  behind it, 1.2 m and 2.4 m at 150° and 210°, and start on their slots. The lab's sensor chain
  (OptiTrack latency, noise and dropouts, the radio, the motor driver) for every robot. Physics step
  2 ms instead of the robot file's 1 ms: the model's motor, wheel, slip, friction and caster tests pass at
  both steps (tests/models, parametrised), and it halves MuJoCo's share of the run. The robots below
  are twin.bench.scale.team(100) (tools/write_scale_scenario.py writes them).
duration_s: 30
sensors: lab
arena: field
plant: mujoco
timing: {physics_dt_s: 0.002}
metrics: {tracking_from_s: 2.0, formation_from_s: 2.0}  # every robot starts on its path or slot
robots:
- name: g00_leader
  start: {x_m: -36.0, y_m: -30.0, heading_deg: 90.0}
  controller:
    type: trajectory_tracking
    trajectory:
      type: circle
      center_m: [-40.0, -30.0]
      radius_m: 4.0
      angular_rate_rad_s: 0.075
      phase_rad: 0.0
- name: g00_f1
  start: {x_m: -36.6, y_m: -31.0392, heading_deg: 90.0}
  controller: {type: formation, leader: g00_leader, distance_m: 1.2, angle_deg: 150.0}
- name: g00_f2
  start: {x_m: -35.4, y_m: -31.0392, heading_deg: 90.0}
  controller: {type: formation, leader: g00_leader, distance_m: 1.2, angle_deg: 210.0}
- name: g00_f3
  start: {x_m: -37.2, y_m: -32.0785, heading_deg: 90.0}
  controller: {type: formation, leader: g00_leader, distance_m: 2.4, angle_deg: 150.0}
- name: g00_f4
  start: {x_m: -34.8, y_m: -32.0785, heading_deg: 90.0}
  controller: {type: formation, leader: g00_leader, distance_m: 2.4, angle_deg: 210.0}
- name: g01_leader
  start: {x_m: -16.1958, y_m: -28.7639, heading_deg: 108.0}
  controller:
    type: trajectory_tracking
    trajectory:
      type: circle
      center_m: [-20.0, -30.0]
      radius_m: 4.0
      angular_rate_rad_s: 0.075
      phase_rad: 0.314159
- name: g01_f1
  start: {x_m: -16.4453, y_m: -29.9377, heading_deg: 108.0}
  controller: {type: formation, leader: g01_leader, distance_m: 1.2, angle_deg: 150.0}
- name: g01_f2
  start: {x_m: -15.304, y_m: -29.5669, heading_deg: 108.0}
  controller: {type: formation, leader: g01_leader, distance_m: 1.2, angle_deg: 210.0}
- name: g01_f3
  start: {x_m: -16.6948, y_m: -31.1115, heading_deg: 108.0}
  controller: {type: formation, leader: g01_leader, distance_m: 2.4, angle_deg: 150.0}
- name: g01_f4
  start: {x_m: -14.4122, y_m: -30.3698, heading_deg: 108.0}
  controller: {type: formation, leader: g01_leader, distance_m: 2.4, angle_deg: 210.0}
- name: g02_leader
  start: {x_m: 3.2361, y_m: -27.6489, heading_deg: 126.0}
  controller:
    type: trajectory_tracking
    trajectory:
      type: circle
      center_m: [0.0, -30.0]
      radius_m: 4.0
      angular_rate_rad_s: 0.075
      phase_rad: 0.628319
- name: g02_f1
  start: {x_m: 3.3615, y_m: -28.8423, heading_deg: 126.0}
  controller: {type: formation, leader: g02_leader, distance_m: 1.2, angle_deg: 150.0}
- name: g02_f2
  start: {x_m: 4.3323, y_m: -28.1369, heading_deg: 126.0}
  controller: {type: formation, leader: g02_leader, distance_m: 1.2, angle_deg: 210.0}
- name: g02_f3
  start: {x_m: 3.4869, y_m: -30.0357, heading_deg: 126.0}
  controller: {type: formation, leader: g02_leader, distance_m: 2.4, angle_deg: 150.0}
- name: g02_f4
  start: {x_m: 5.4286, y_m: -28.625, heading_deg: 126.0}
  controller: {type: formation, leader: g02_leader, distance_m: 2.4, angle_deg: 210.0}
- name: g03_leader
  start: {x_m: 22.3511, y_m: -26.7639, heading_deg: 144.0}
  controller:
    type: trajectory_tracking
    trajectory:
      type: circle
      center_m: [20.0, -30.0]
      radius_m: 4.0
      angular_rate_rad_s: 0.075
      phase_rad: 0.942478
- name: g03_f1
  start: {x_m: 22.8392, y_m: -27.8602, heading_deg: 144.0}
  controller: {type: formation, leader: g03_leader, distance_m: 1.2, angle_deg: 150.0}
- name: g03_f2
  start: {x_m: 23.5446, y_m: -26.8894, heading_deg: 144.0}
  controller: {type: formation, leader: g03_leader, distance_m: 1.2, angle_deg: 210.0}
- name: g03_f3
  start: {x_m: 23.3273, y_m: -28.9564, heading_deg: 144.0}
  controller: {type: formation, leader: g03_leader, distance_m: 2.4, angle_deg: 150.0}
- name: g03_f4
  start: {x_m: 24.738, y_m: -27.0148, heading_deg: 144.0}
  controller: {type: formation, leader: g03_leader, distance_m: 2.4, angle_deg: 210.0}
- name: g04_leader
  start: {x_m: 41.2361, y_m: -26.1958, heading_deg: 162.0}
  controller:
    type: trajectory_tracking
    trajectory:
      type: circle
      center_m: [40.0, -30.0]
      radius_m: 4.0
      angular_rate_rad_s: 0.075
      phase_rad: 1.256637
- name: g04_f1
  start: {x_m: 42.039, y_m: -27.0875, heading_deg: 162.0}
  controller: {type: formation, leader: g04_leader, distance_m: 1.2, angle_deg: 150.0}
- name: g04_f2
  start: {x_m: 42.4098, y_m: -25.9463, heading_deg: 162.0}
  controller: {type: formation, leader: g04_leader, distance_m: 1.2, angle_deg: 210.0}
- name: g04_f3
  start: {x_m: 42.842, y_m: -27.9793, heading_deg: 162.0}
  controller: {type: formation, leader: g04_leader, distance_m: 2.4, angle_deg: 150.0}
- name: g04_f4
  start: {x_m: 43.5836, y_m: -25.6968, heading_deg: 162.0}
  controller: {type: formation, leader: g04_leader, distance_m: 2.4, angle_deg: 210.0}
- name: g05_leader
  start: {x_m: -40.0, y_m: -6.0, heading_deg: 180.0}
  controller:
    type: trajectory_tracking
    trajectory:
      type: circle
      center_m: [-40.0, -10.0]
      radius_m: 4.0
      angular_rate_rad_s: 0.075
      phase_rad: 1.570796
- name: g05_f1
  start: {x_m: -38.9608, y_m: -6.6, heading_deg: 180.0}
  controller: {type: formation, leader: g05_leader, distance_m: 1.2, angle_deg: 150.0}
- name: g05_f2
  start: {x_m: -38.9608, y_m: -5.4, heading_deg: 180.0}
  controller: {type: formation, leader: g05_leader, distance_m: 1.2, angle_deg: 210.0}
- name: g05_f3
  start: {x_m: -37.9215, y_m: -7.2, heading_deg: 180.0}
  controller: {type: formation, leader: g05_leader, distance_m: 2.4, angle_deg: 150.0}
- name: g05_f4
  start: {x_m: -37.9215, y_m: -4.8, heading_deg: 180.0}
  controller: {type: formation, leader: g05_leader, distance_m: 2.4, angle_deg: 210.0}
- name: g06_leader
  start: {x_m: -21.2361, y_m: -6.1958, heading_deg: 198.0}
  controller:
    type: trajectory_tracking
    trajectory:
      type: circle
      center_m: [-20.0, -10.0]
      radius_m: 4.0
      angular_rate_rad_s: 0.075
      phase_rad: 1.884956
- name: g06_f1
  start: {x_m: -20.0623, y_m: -6.4453, heading_deg: 198.0}
  controller: {type: formation, leader: g06_leader, distance_m: 1.2, angle_deg: 150.0}
- name: g06_f2
  start: {x_m: -20.4331, y_m: -5.304, heading_deg: 198.0}
  controller: {type: formation, leader: g06_leader, distance_m: 1.2, angle_deg: 210.0}
- name: g06_f3
  start: {x_m: -18.8885, y_m: -6.6948, heading_deg: 198.0}
  controller: {type: formation, leader: g06_leader, distance_m: 2.4, angle_deg: 150.0}
- name: g06_f4
  start: {x_m: -19.6302, y_m: -4.4122, heading_deg: 198.0}
  controller: {type: formation, leader: g06_leader, distance_m: 2.4, angle_deg: 210.0}
- name: g07_leader
  start: {x_m: -2.3511, y_m: -6.7639, heading_deg: 216.0}
  controller:
    type: trajectory_tracking
    trajectory:
      type: circle
      center_m: [0.0, -10.0]
      radius_m: 4.0
      angular_rate_rad_s: 0.075
      phase_rad: 2.199115
- name: g07_f1
  start: {x_m: -1.1577, y_m: -6.6385, heading_deg: 216.0}
  controller: {type: formation, leader: g07_leader, distance_m: 1.2, angle_deg: 150.0}
- name: g07_f2
  start: {x_m: -1.8631, y_m: -5.6677, heading_deg: 216.0}
  controller: {type: formation, leader: g07_leader, distance_m: 1.2, angle_deg: 210.0}
- name: g07_f3
  start: {x_m: 0.0357, y_m: -6.5131, heading_deg: 216.0}
  controller: {type: formation, leader: g07_leader, distance_m: 2.4, angle_deg: 150.0}
- name: g07_f4
  start: {x_m: -1.375, y_m: -4.5714, heading_deg: 216.0}
  controller: {type: formation, leader: g07_leader, distance_m: 2.4, angle_deg: 210.0}
- name: g08_leader
  start: {x_m: 16.7639, y_m: -7.6489, heading_deg: 234.0}
  controller:
    type: trajectory_tracking
    trajectory:
      type: circle
      center_m: [20.0, -10.0]
      radius_m: 4.0
      angular_rate_rad_s: 0.075
      phase_rad: 2.513274
- name: g08_f1
  start: {x_m: 17.8602, y_m: -7.1608, heading_deg: 234.0}
  controller: {type: formation, leader: g08_leader, distance_m: 1.2, angle_deg: 150.0}
- name: g08_f2
  start: {x_m: 16.8894, y_m: -6.4554, heading_deg: 234.0}
  controller: {type: formation, leader: g08_leader, distance_m: 1.2, angle_deg: 210.0}
- name: g08_f3
  start: {x_m: 18.9564, y_m: -6.6727, heading_deg: 234.0}
  controller: {type: formation, leader: g08_leader, distance_m: 2.4, angle_deg: 150.0}
- name: g08_f4
  start: {x_m: 17.0148, y_m: -5.262, heading_deg: 234.0}
  controller: {type: formation, leader: g08_leader, distance_m: 2.4, angle_deg: 210.0}
- name: g09_leader
  start: {x_m: 36.1958, y_m: -8.7639, heading_deg: 252.0}
  controller:
    type: trajectory_tracking
    trajectory:
      type: circle
      center_m: [40.0, -10.0]
      radius_m: 4.0
      angular_rate_rad_s: 0.075
      phase_rad: 2.827433
- name: g09_f1
  start: {x_m: 37.0875, y_m: -7.961, heading_deg: 252.0}
  controller: {type: formation, leader: g09_leader, distance_m: 1.2, angle_deg: 150.0}
- name: g09_f2
  start: {x_m: 35.9463, y_m: -7.5902, heading_deg: 252.0}
  controller: {type: formation, leader: g09_leader, distance_m: 1.2, angle_deg: 210.0}
- name: g09_f3
  start: {x_m: 37.9793, y_m: -7.158, heading_deg: 252.0}
  controller: {type: formation, leader: g09_leader, distance_m: 2.4, angle_deg: 150.0}
- name: g09_f4
  start: {x_m: 35.6968, y_m: -6.4164, heading_deg: 252.0}
  controller: {type: formation, leader: g09_leader, distance_m: 2.4, angle_deg: 210.0}
- name: g10_leader
  start: {x_m: -44.0, y_m: 10.0, heading_deg: 270.0}
  controller:
    type: trajectory_tracking
    trajectory:
      type: circle
      center_m: [-40.0, 10.0]
      radius_m: 4.0
      angular_rate_rad_s: 0.075
      phase_rad: 3.141593
- name: g10_f1
  start: {x_m: -43.4, y_m: 11.0392, heading_deg: 270.0}
  controller: {type: formation, leader: g10_leader, distance_m: 1.2, angle_deg: 150.0}
- name: g10_f2
  start: {x_m: -44.6, y_m: 11.0392, heading_deg: 270.0}
  controller: {type: formation, leader: g10_leader, distance_m: 1.2, angle_deg: 210.0}
- name: g10_f3
  start: {x_m: -42.8, y_m: 12.0785, heading_deg: 270.0}
  controller: {type: formation, leader: g10_leader, distance_m: 2.4, angle_deg: 150.0}
- name: g10_f4
  start: {x_m: -45.2, y_m: 12.0785, heading_deg: 270.0}
  controller: {type: formation, leader: g10_leader, distance_m: 2.4, angle_deg: 210.0}
- name: g11_leader
  start: {x_m: -23.8042, y_m: 8.7639, heading_deg: 288.0}
  controller:
    type: trajectory_tracking
    trajectory:
      type: circle
      center_m: [-20.0, 10.0]
      radius_m: 4.0
      angular_rate_rad_s: 0.075
      phase_rad: 3.455752
- name: g11_f1
  start: {x_m: -23.5547, y_m: 9.9377, heading_deg: 288.0}
  controller: {type: formation, leader: g11_leader, distance_m: 1.2, angle_deg: 150.0}
- name: g11_f2
  start: {x_m: -24.696, y_m: 9.5669, heading_deg: 288.0}
  controller: {type: formation, leader: g11_leader, distance_m: 1.2, angle_deg: 210.0}
- name: g11_f3
  start: {x_m: -23.3052, y_m: 11.1115, heading_deg: 288.0}
  controller: {type: formation, leader: g11_leader, distance_m: 2.4, angle_deg: 150.0}
- name: g11_f4
  start: {x_m: -25.5878, y_m: 10.3698, heading_deg: 288.0}
  controller: {type: formation, leader: g11_leader, distance_m: 2.4, angle_deg: 210.0}
- name: g12_leader
  start: {x_m: -3.2361, y_m: 7.6489, heading_deg: 306.0}
  controller:
    type: trajectory_tracking
    trajectory:
      type: circle
      center_m: [0.0, 10.0]
      radius_m: 4.0
      angular_rate_rad_s: 0.075
      phase_rad: 3.769911
- name: g12_f1
  start: {x_m: -3.3615, y_m: 8.8423, heading_deg: 306.0}
  controller: {type: formation, leader: g12_leader, distance_m: 1.2, angle_deg: 150.0}
- name: g12_f2
  start: {x_m: -4.3323, y_m: 8.1369, heading_deg: 306.0}
  controller: {type: formation, leader: g12_leader, distance_m: 1.2, angle_deg: 210.0}
- name: g12_f3
  start: {x_m: -3.4869, y_m: 10.0357, heading_deg: 306.0}
  controller: {type: formation, leader: g12_leader, distance_m: 2.4, angle_deg: 150.0}
- name: g12_f4
  start: {x_m: -5.4286, y_m: 8.625, heading_deg: 306.0}
  controller: {type: formation, leader: g12_leader, distance_m: 2.4, angle_deg: 210.0}
- name: g13_leader
  start: {x_m: 17.6489, y_m: 6.7639, heading_deg: 324.0}
  controller:
    type: trajectory_tracking
    trajectory:
      type: circle
      center_m: [20.0, 10.0]
      radius_m: 4.0
      angular_rate_rad_s: 0.075
      phase_rad: 4.08407
- name: g13_f1
  start: {x_m: 17.1608, y_m: 7.8602, heading_deg: 324.0}
  controller: {type: formation, leader: g13_leader, distance_m: 1.2, angle_deg: 150.0}
- name: g13_f2
  start: {x_m: 16.4554, y_m: 6.8894, heading_deg: 324.0}
  controller: {type: formation, leader: g13_leader, distance_m: 1.2, angle_deg: 210.0}
- name: g13_f3
  start: {x_m: 16.6727, y_m: 8.9564, heading_deg: 324.0}
  controller: {type: formation, leader: g13_leader, distance_m: 2.4, angle_deg: 150.0}
- name: g13_f4
  start: {x_m: 15.262, y_m: 7.0148, heading_deg: 324.0}
  controller: {type: formation, leader: g13_leader, distance_m: 2.4, angle_deg: 210.0}
- name: g14_leader
  start: {x_m: 38.7639, y_m: 6.1958, heading_deg: 342.0}
  controller:
    type: trajectory_tracking
    trajectory:
      type: circle
      center_m: [40.0, 10.0]
      radius_m: 4.0
      angular_rate_rad_s: 0.075
      phase_rad: 4.39823
- name: g14_f1
  start: {x_m: 37.961, y_m: 7.0875, heading_deg: 342.0}
  controller: {type: formation, leader: g14_leader, distance_m: 1.2, angle_deg: 150.0}
- name: g14_f2
  start: {x_m: 37.5902, y_m: 5.9463, heading_deg: 342.0}
  controller: {type: formation, leader: g14_leader, distance_m: 1.2, angle_deg: 210.0}
- name: g14_f3
  start: {x_m: 37.158, y_m: 7.9793, heading_deg: 342.0}
  controller: {type: formation, leader: g14_leader, distance_m: 2.4, angle_deg: 150.0}
- name: g14_f4
  start: {x_m: 36.4164, y_m: 5.6968, heading_deg: 342.0}
  controller: {type: formation, leader: g14_leader, distance_m: 2.4, angle_deg: 210.0}
- name: g15_leader
  start: {x_m: -40.0, y_m: 26.0, heading_deg: 360.0}
  controller:
    type: trajectory_tracking
    trajectory:
      type: circle
      center_m: [-40.0, 30.0]
      radius_m: 4.0
      angular_rate_rad_s: 0.075
      phase_rad: 4.712389
- name: g15_f1
  start: {x_m: -41.0392, y_m: 26.6, heading_deg: 360.0}
  controller: {type: formation, leader: g15_leader, distance_m: 1.2, angle_deg: 150.0}
- name: g15_f2
  start: {x_m: -41.0392, y_m: 25.4, heading_deg: 360.0}
  controller: {type: formation, leader: g15_leader, distance_m: 1.2, angle_deg: 210.0}
- name: g15_f3
  start: {x_m: -42.0785, y_m: 27.2, heading_deg: 360.0}
  controller: {type: formation, leader: g15_leader, distance_m: 2.4, angle_deg: 150.0}
- name: g15_f4
  start: {x_m: -42.0785, y_m: 24.8, heading_deg: 360.0}
  controller: {type: formation, leader: g15_leader, distance_m: 2.4, angle_deg: 210.0}
- name: g16_leader
  start: {x_m: -18.7639, y_m: 26.1958, heading_deg: 378.0}
  controller:
    type: trajectory_tracking
    trajectory:
      type: circle
      center_m: [-20.0, 30.0]
      radius_m: 4.0
      angular_rate_rad_s: 0.075
      phase_rad: 5.026548
- name: g16_f1
  start: {x_m: -19.9377, y_m: 26.4453, heading_deg: 378.0}
  controller: {type: formation, leader: g16_leader, distance_m: 1.2, angle_deg: 150.0}
- name: g16_f2
  start: {x_m: -19.5669, y_m: 25.304, heading_deg: 378.0}
  controller: {type: formation, leader: g16_leader, distance_m: 1.2, angle_deg: 210.0}
- name: g16_f3
  start: {x_m: -21.1115, y_m: 26.6948, heading_deg: 378.0}
  controller: {type: formation, leader: g16_leader, distance_m: 2.4, angle_deg: 150.0}
- name: g16_f4
  start: {x_m: -20.3698, y_m: 24.4122, heading_deg: 378.0}
  controller: {type: formation, leader: g16_leader, distance_m: 2.4, angle_deg: 210.0}
- name: g17_leader
  start: {x_m: 2.3511, y_m: 26.7639, heading_deg: 396.0}
  controller:
    type: trajectory_tracking
    trajectory:
      type: circle
      center_m: [0.0, 30.0]
      radius_m: 4.0
      angular_rate_rad_s: 0.075
      phase_rad: 5.340708
- name: g17_f1
  start: {x_m: 1.1577, y_m: 26.6385, heading_deg: 396.0}
  controller: {type: formation, leader: g17_leader, distance_m: 1.2, angle_deg: 150.0}
- name: g17_f2
  start: {x_m: 1.8631, y_m: 25.6677, heading_deg: 396.0}
  controller: {type: formation, leader: g17_leader, distance_m: 1.2, angle_deg: 210.0}
- name: g17_f3
  start: {x_m: -0.0357, y_m: 26.5131, heading_deg: 396.0}
  controller: {type: formation, leader: g17_leader, distance_m: 2.4, angle_deg: 150.0}
- name: g17_f4
  start: {x_m: 1.375, y_m: 24.5714, heading_deg: 396.0}
  controller: {type: formation, leader: g17_leader, distance_m: 2.4, angle_deg: 210.0}
- name: g18_leader
  start: {x_m: 23.2361, y_m: 27.6489, heading_deg: 414.0}
  controller:
    type: trajectory_tracking
    trajectory:
      type: circle
      center_m: [20.0, 30.0]
      radius_m: 4.0
      angular_rate_rad_s: 0.075
      phase_rad: 5.654867
- name: g18_f1
  start: {x_m: 22.1398, y_m: 27.1608, heading_deg: 414.0}
  controller: {type: formation, leader: g18_leader, distance_m: 1.2, angle_deg: 150.0}
- name: g18_f2
  start: {x_m: 23.1106, y_m: 26.4554, heading_deg: 414.0}
  controller: {type: formation, leader: g18_leader, distance_m: 1.2, angle_deg: 210.0}
- name: g18_f3
  start: {x_m: 21.0436, y_m: 26.6727, heading_deg: 414.0}
  controller: {type: formation, leader: g18_leader, distance_m: 2.4, angle_deg: 150.0}
- name: g18_f4
  start: {x_m: 22.9852, y_m: 25.262, heading_deg: 414.0}
  controller: {type: formation, leader: g18_leader, distance_m: 2.4, angle_deg: 210.0}
- name: g19_leader
  start: {x_m: 43.8042, y_m: 28.7639, heading_deg: 432.0}
  controller:
    type: trajectory_tracking
    trajectory:
      type: circle
      center_m: [40.0, 30.0]
      radius_m: 4.0
      angular_rate_rad_s: 0.075
      phase_rad: 5.969026
- name: g19_f1
  start: {x_m: 42.9125, y_m: 27.961, heading_deg: 432.0}
  controller: {type: formation, leader: g19_leader, distance_m: 1.2, angle_deg: 150.0}
- name: g19_f2
  start: {x_m: 44.0537, y_m: 27.5902, heading_deg: 432.0}
  controller: {type: formation, leader: g19_leader, distance_m: 1.2, angle_deg: 210.0}
- name: g19_f3
  start: {x_m: 42.0207, y_m: 27.158, heading_deg: 432.0}
  controller: {type: formation, leader: g19_leader, distance_m: 2.4, angle_deg: 150.0}
- name: g19_f4
  start: {x_m: 44.3032, y_m: 26.4164, heading_deg: 432.0}
  controller: {type: formation, leader: g19_leader, distance_m: 2.4, angle_deg: 210.0}
