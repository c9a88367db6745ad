id: ch3_sim5_fire
description: Three QGVs carry three UAVs to a search area; the UAVs search in formation, the first follower UAV sees the fire, the leader WMR fits its spread model, the UAVs circle its perimeter 120° apart, then land on their carriers (thesis §3.6.5, Figs. 3.19–3.21)
thesis_section: 3.6.5
notes: >-
  The thesis's WMR starts (leader (17.5, −43) at 60°, F1 (15, −47.33) at 45°, F2 (20, −47) at 60°) and slots
  (5 m @150° and @210°), its fire spot at (0, −25) and its 120° formation angle on the ellipse; everything
  the thesis leaves open is decided here (docs/fire_mission.md). The WMR leader drives an open polyline,
  4 m along its start heading then 5.9 m to the north-west, to the drop point (16.5, −34.5) at 0.25 m/s
  (corner blend 4 m: the followers 5 m out then need at most 0.56 m/s), and stops there (≈ 40 s); its
  followers keep their slots. The UAVs take off from the stopped carriers at 42 s to 12, 13.5 and 15 m (each
  its own height, so crossing paths never meet), search in the leader–follower formation of eqs. 3.36–3.39
  with 5 m slots at 150° and 210° (the thesis prints 0.5 m for the second UAV, which would put two
  0.5 m-wide vehicles and their cameras' footprints on top of each other: ch3_sim5_fire_thesis_slots keeps
  it), along x = 12 m northward at 0.8 m/s: the first follower, on the leader's west side, is the one whose
  camera reaches the fire. The fire burns from 30 s before the mission at 0.045 m/s (head fire) under a
  2 m/s wind toward 120°. After the alarm the UAVs ring the first detection for 10 s, then follow the
  leader WMR's perimeter path 2 m outside the predicted front for 60 s, re-planned every 10 s, and return.
duration_s: 230
sensors: ideal
arena: field
robots:
  - name: leader
    start: {x_m: 17.5, y_m: -43.0, heading_deg: 60}
    controller:
      type: trajectory_tracking
      v_max_m_s: 0.6
      w_max_rad_s: 1.5
      trajectory:
        type: polyline
        closed: false
        speed_m_s: 0.25
        blend_radius_m: 4.0
        corners_m: [[17.5, -43.0], [19.5, -39.536], [16.5, -34.5]]
  - name: f1
    start: {x_m: 15.0, y_m: -47.33, heading_deg: 45}
    controller: {type: formation, leader: leader, distance_m: 5.0, angle_deg: 150, v_max_m_s: 0.6, w_max_rad_s: 1.5}
  - name: f2
    start: {x_m: 20.0, y_m: -47.0, heading_deg: 60}
    controller: {type: formation, leader: leader, distance_m: 5.0, angle_deg: 210, v_max_m_s: 0.6, w_max_rad_s: 1.5}
fire:
  ignition_m: [0.0, -25.0]
  head_rate_m_s: 0.045
  wind_m_s: 2.0
  wind_dir_deg: 120
  t_ignition_s: -30.0
aerial:
  takeoff_s: 42.0
  altitude_m: 12.0
  search_path_m: [[12.0, -36.0], [12.0, -5.0]]
  search_speed_m_s: 0.8
  uavs:
    - {name: uav1, carrier: leader}
    - {name: uav2, carrier: f1, distance_m: 5.0, angle_deg: 150, altitude_offset_m: 1.5}
    - {name: uav3, carrier: f2, distance_m: 5.0, angle_deg: 210, altitude_offset_m: 3.0}
