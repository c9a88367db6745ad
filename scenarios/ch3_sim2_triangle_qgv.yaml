base: ch3_sim2_triangle
id: ch3_sim2_triangle_qgv
description: ch3_sim2_triangle with QGV-sized spacing (0.75 m slots, starts 0.55 m apart) so the physics plant runs it without contact (thesis §3.6.2, Figs. 3.10–3.12)
notes: >-
  The thesis's leader, circle, start line, headings, slot angles (F1 135°, F2 225°) and 23 s; two values
  changed so that QGV bodies fit (see ch3_sim2_triangle's notes: its printed starts overlap, 0.30 m and
  0.25 m apart for 0.43 m wide robots). The slots are 0.75 m instead of 0.5 m (the thesis's own lab
  value, §3.7.2), and the followers start on the leader's start line 0.55 m to either side (the lab
  experiment's spacing) instead of 0.30 m / 0.25 m: F1 (0.55, −0.1), F2 (1.65, −0.1). Ideal sensors,
  physics plant: this is the scenario that carries issue 3's physics bound for §3.6.2.
plant: mujoco
robots:
  - name: leader
    start: {x_m: 1.1, y_m: -0.1, heading_deg: 100}
    controller:
      type: trajectory_tracking
      trajectory: {type: circle, center_m: [0.0, 0.0], radius_m: 1.0, angular_rate_rad_s: 0.25}
  - name: f1
    start: {x_m: 0.55, y_m: -0.1, heading_deg: 100}
    controller: {type: formation, leader: leader, distance_m: 0.75, angle_deg: 135}
  - name: f2
    start: {x_m: 1.65, y_m: -0.1, heading_deg: 100}
    controller: {type: formation, leader: leader, distance_m: 0.75, angle_deg: 225}
