base: ch3_sim5_fire
id: ch3_sim5_fire_thesis_slots
description: ch3_sim5_fire with the thesis's printed UAV slots (5 m @150° and 0.5 m @210°, §3.6.5)
notes: >-
  The thesis prints 0.5 m for the second follower UAV's slot (the first's and the WMRs' are 5 m). At 0.5 m
  the two UAVs fly 0.5 m apart horizontally: their rotor discs (out to 0.33 m from each centre) overlap in
  plan, and only their heights (12 and 15 m) keep them apart; their cameras' footprints all but coincide. ch3_sim5_fire flies
  5 m (docs/fire_mission.md).
aerial:
  takeoff_s: 42.0
  altitude_m: 12.0
  search_path_m: [[12.0, -36.0], [12.0, -5.0]]
  search_speed_m_s: 0.8
  uavs:
    - {name: uav1, carrier: leader}
    - {name: uav2, carrier: f1, distance_m: 5.0, angle_deg: 150, altitude_offset_m: 1.5}
    - {name: uav3, carrier: f2, distance_m: 0.5, angle_deg: 210, altitude_offset_m: 3.0}
