id: ch4_sim1_graph
description: Four QGVs in a diamond; the leader's left motor loses 90 % at 80 s, F1 becomes leader and F3 takes F1's place by the embedded graph reconfiguration (thesis §4.3.1, Figs. 4.7–4.10)
thesis_section: 4.3.1
notes: >-
  The thesis's starts, slots (F1 5√2 m @225°, F2 5√2 m @135°, F3 5 m @180°, the project's counter-clockwise
  convention) and fault (γ = 0.9 on the leader's left motor at 80 s). Leader path (not given by the thesis):
  a straight line east from (1, −1) at 0.43 m/s, as in ch4_sim2; the printed starts fit the slots for a
  leader heading east (F1 1.4 m, F2 1.4 m and F3 5.1 m from their slots at t = 0). The thesis assumes the
  fault diagnosed (Remark 4.5); here the leader's own FDD diagnoses it (fdd on every robot). Re-assignment
  by the graph method (§4.2.1): the embedded reconfiguration for a leader fault makes F1 the leader and
  moves F3 into F1's slot, so G, H and T are the thesis's (§4.3.1), written with the decision event. Where
  the new leader goes is not said in the thesis: F1 tracks the mission's reference translated to its slot
  at decision time (a parallel copy of the path: the team keeps its heading and speed, and the parked old
  leader, on the original path, is not driven into). The old leader leaves 2 m at 0.1 m/s 45° to its
  left and stops. Every robot runs the impedance avoidance (Remark 4.1). Followers v_max = 0.6 m/s,
  ω_max = 1.5 rad/s (as ch3_sim3). 130 s: the reconfiguration takes about 40 s (F2 and F3 fall back by
  5 m and 10 m behind the new leader).
duration_s: 130
sensors: ideal
arena: field
robots:
  - name: leader
    start: {x_m: 1.0, y_m: -1.0, heading_deg: 60}
    controller:
      type: trajectory_tracking
      avoidance: true
      fdd: true
      trajectory: {type: polyline, corners_m: [[1.0, -1.0], [70.0, -1.0]], speed_m_s: 0.43, closed: false}
  - name: f1
    start: {x_m: -5.0, y_m: -7.0, heading_deg: 60}
    controller: {type: formation, leader: leader, distance_m: 7.0710678, angle_deg: 225, avoidance: true, fdd: true,
                 v_max_m_s: 0.6, w_max_rad_s: 1.5}
  - name: f2
    start: {x_m: -5.0, y_m: 3.0, heading_deg: 60}
    controller: {type: formation, leader: leader, distance_m: 7.0710678, angle_deg: 135, avoidance: true, fdd: true,
                 v_max_m_s: 0.6, w_max_rad_s: 1.5}
  - name: f3
    start: {x_m: -9.0, y_m: -2.0, heading_deg: 60}
    controller: {type: formation, leader: leader, distance_m: 5.0, angle_deg: 180, avoidance: true, fdd: true,
                 v_max_m_s: 0.6, w_max_rad_s: 1.5}
faults:
  - {robot: leader, wheel: left, t_s: 80.0, kind: loss_of_effectiveness, gamma: 0.9}
ftcc:
  method: graph
  park_distance_m: 2.0
  park_speed_m_s: 0.1
metrics:
  tracking_from_s: 10
  formation_from_s: 40
  after_decision_s: 45
